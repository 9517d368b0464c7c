"""Config helpers shared by every package: the parameter error, reading a YAML file, finding a shipped file.

ROS-free (``ament_index_python`` only when a colcon install has to be searched), so a ROS-free module or a node that
needs nothing else does not load rclpy or a physics package by importing these.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import yaml

__all__ = ["ParameterError", "read_yaml", "shipped_config"]


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message names the parameter and the problem."""


def read_yaml(file: Path, what: str, error: type[ValueError] = ParameterError) -> Any:
    """The content of a YAML file; ``error`` (naming the file and ``what`` it is) if unreadable or not YAML."""
    try:
        text = file.read_text()
    except OSError as failure:
        raise error(f"{file}: cannot read the {what} ({failure.strerror})") from failure
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as failure:
        raise error(f"{file}: not valid YAML: {failure}") from failure


def shipped_config(package: str, filename: str, folder: str = "config") -> Path:
    """Path of ``<folder>/<filename>`` of a workspace package.

    The source tree comes first (``src/<pkg>/<folder>``, what an editable pip install runs from); a colcon install
    has it in the package's ament share directory instead.
    """
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin is not None:
        source = Path(spec.origin).resolve().parent.parent / folder / filename
        if source.is_file():
            return source
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package)) / folder / filename
