"""gfvsi tools: bag analysis, the controller comparison, tables of a run, presets and loop margins.

``gfvsi_tools.read_run(path)`` (:func:`gfvsi_tools.tables.read_run`) gives a run's topics as pandas tables; pandas is
imported on first use only.
"""

from typing import Any

__all__ = ["read_run"]


def __getattr__(name: str) -> Any:
    if name == "read_run":
        from .tables import read_run

        return read_run
    raise AttributeError(f"module 'gfvsi_tools' has no attribute {name!r}")
