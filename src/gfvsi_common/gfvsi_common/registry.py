"""The controller presets: one registry of every controller the graph and the tools can run.

A preset is one row, :class:`ControllerPreset`: its name (what a scenario's ``controller`` and ``--controller``
say), the id its commands carry, the node that runs it, a factory building the controller (:mod:`.controller`'s
protocol) from the system and a tuning file, the tuning file it ships, how to read the design box from such a file,
and its LTI form if it has one (for the loop analysis). Every row comes through the Python entry point group
:data:`ENTRY_POINT_GROUP`, the shipped ones (``hinf``, ``hinf_paper`` from hinf_controller; ``pr``, ``pr_paper``,
``pr_paper_il`` from pr_baseline) as any other package's: a package adds a controller by declaring, in its own
``pyproject.toml``::

    [project.entry-points."gfvsi.controllers"]
    my_preset = "my_package.module:PRESET"

where ``PRESET`` is a :class:`ControllerPreset` (or a sequence of them), with no edit to gfvsi. The registry is
read once per process; names, ids and the node parameters of the rows are checked against each other then
(:class:`RegistryError` names the entry points that disagree).

Node names: presets that name the same node run on it one at a time (the ``preset`` parameter) and so share its
parameters: the file parameter (``design_file``, ``gains_file``, ...) and the read-only options (:class:`NodeOption`,
e.g. hinf's ``backend``). A node's default preset is the first of its presets by name. Two presets on different
nodes can run together and swap (``active``).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gfvsi_interfaces.schema import PLANT_NODE, RECORDER_NODE, REFGEN_NODE

from .controller import Controller, Sensed

if TYPE_CHECKING:
    from .design_box import DesignBox

# The system a factory builds for is inverter_plant.SystemParameters and an LTI form a control.StateSpace: both of
# layers above this one, so they are Any here (the rows' own modules type them).
SystemParameters = Any

__all__ = ["ENTRY_POINT_GROUP", "ControllerPreset", "NodeOption", "RegistryError", "build", "node_presets", "preset",
           "presets", "rows"]

ENTRY_POINT_GROUP = "gfvsi.controllers"
#: the controller node's own parameters (gfvsi_bringup.controller_node), which no preset may declare again
NODE_PARAMETERS = ("preset", "system_file", "active", "active_from_step", "min_readers")
#: the graph's other nodes (gfvsi_interfaces.schema), which no preset may name as its node
OTHER_NODES = (PLANT_NODE, REFGEN_NODE, RECORDER_NODE)
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")  # a ROS node name and a Python identifier alike


class RegistryError(ValueError):
    """The registered presets are inconsistent, or a name is unknown; the message names the rows."""


@dataclass(frozen=True)
class NodeOption:
    """A read-only string parameter of a controller node, handed to its presets' factory by name.

    ``choices`` (if not empty) are the values allowed; ``default`` must be one of them.
    """

    name: str
    default: str
    description: str
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class ControllerPreset:
    """One controller preset.

    Attributes
    ----------
    name : str
        The preset's name (``controller: <name>`` in a scenario, ``--controller <name>``).
    command_id : int
        The ``controller`` field of its commands, >= 0, unique among the presets (bags name the preset by it).
    node : str
        The node that runs it (a ROS node name; scenarios address it there, e.g. to swap with ``active``).
    factory : callable
        ``factory(params, file, **options) -> Controller``: the controller for the system ``params``
        (:class:`inverter_plant.SystemParameters`) from the tuning ``file`` (Path), with the node's ``options``
        (:attr:`options`, by name; none for most). May raise ``ValueError`` (e.g. a file made for another inverter)
        and warn (``warnings.warn``) about what the node should log.
    shipped_file : callable
        ``shipped_file(system) -> Path``: the tuning file the preset ships for the inverter ``system``, its system file
        (a Path: a file of its own may lie beside it) or its parameters (:class:`inverter_plant.SystemParameters`).
        May raise :class:`gfvsi_common.config.ParameterError` naming what to run to make one.
    design_box : callable
        ``design_box(file, params) -> DesignBox | None``: the grid ``file`` was designed for; with ``params`` not
        None, raises :class:`gfvsi_common.config.ParameterError` if the file cannot run on that system (invalid,
        made for another inverter), so a scenario is refused before anything starts.
    lti : callable or None
        ``lti(params, file) -> control.StateSpace``: the unsaturated law as a discrete LTI system with output
        ``v_inv`` and inputs named for :func:`inverter_plant.sampled_loop.closed_loop` (``e``, ``i_ref``,
        ``i_inv``, ``v_pcc``, ``i_l``); None for a controller without one (e.g. an MPC), which the loop analysis
        then skips.
    file_parameter : str
        The node's read-only parameter naming a tuning file in place of the shipped one.
    options : tuple of NodeOption
        Further read-only parameters of the node, handed to ``factory``.
    summary : str
        One line: what the preset is.
    """

    name: str
    command_id: int
    node: str
    factory: Callable[..., Controller]
    shipped_file: Callable[[SystemParameters | Path], Path]
    design_box: Callable[[Path, SystemParameters | None], DesignBox | None]
    lti: Callable[[SystemParameters, Path], Any] | None = None
    file_parameter: str = "file"
    options: tuple[NodeOption, ...] = ()
    summary: str = ""

    def build(self, params: SystemParameters, file: Path | None = None, **options: str) -> Controller:
        """Return the controller for ``params`` from ``file`` (default: the shipped one); see :func:`build`."""
        return build(self, params, file, **options)


def build(row: ControllerPreset, params: SystemParameters, file: Path | None = None, **options: str) -> Controller:
    """Build ``row``'s controller for the system ``params`` from ``file`` (default: its shipped file).

    ``options`` are the node's (:attr:`ControllerPreset.options`; those not given take their defaults).

    Raises
    ------
    RegistryError
        An option the row does not declare or a value outside its choices; or the factory's result does not fit
        the protocol (:class:`gfvsi_common.controller.Controller`) or reads a signal that is not sensed.
    """
    declared = {option.name: option for option in row.options}
    unknown = sorted(set(options) - set(declared))
    if unknown:
        raise RegistryError(f"preset {row.name!r} takes the options {sorted(declared)}, not {unknown}")
    values = {name: options.get(name, option.default) for name, option in declared.items()}
    for name, value in values.items():
        if declared[name].choices and value not in declared[name].choices:
            raise RegistryError(f"{row.node}'s {name!r} must be one of {list(declared[name].choices)}, got {value!r}")
    controller = row.factory(params, file if file is not None else row.shipped_file(params), **values)
    if not isinstance(controller, Controller):
        raise RegistryError(f"preset {row.name!r}: its factory returned a {type(controller).__name__}, which lacks "
                            "compute, update, reset, inputs or design_box (gfvsi_common.controller.Controller)")
    unsensed = [name for name in controller.inputs if name not in Sensed._fields]
    if unsensed:
        raise RegistryError(f"preset {row.name!r} reads {unsensed}, which a controller does not sense; it may read "
                            f"{list(Sensed._fields)}")
    return controller


def _rows_of(loaded: Any, where: str) -> list[ControllerPreset]:
    """Return the rows an entry point's object holds (one row or an iterable of rows)."""
    found = [loaded] if isinstance(loaded, ControllerPreset) else list(loaded) if isinstance(loaded, Iterable) else []
    if not found or not all(isinstance(row, ControllerPreset) for row in found):
        raise RegistryError(f"entry point {where} of group {ENTRY_POINT_GROUP!r} must name a ControllerPreset or a "
                            f"sequence of them, got {type(loaded).__name__}")
    return found


def check(entries: Iterable[tuple[str, ControllerPreset]]) -> dict[str, ControllerPreset]:
    """Check rows (each with where it was registered) against each other; return them by name, in name order.

    Raises
    ------
    RegistryError
        Naming both registrations of a repeated name or id, and the rows of a node that declare different node
        parameters; or a name that is not a ROS name, a reserved node or parameter, a negative id.
    """
    by_name: dict[str, tuple[str, ControllerPreset]] = {}
    by_id: dict[int, tuple[str, ControllerPreset]] = {}
    by_node: dict[str, tuple[str, ControllerPreset]] = {}
    problems: list[str] = []
    for where, row in entries:
        for what, name in (("name", row.name), ("node", row.node), ("file_parameter", row.file_parameter),
                           *(("option", option.name) for option in row.options)):
            if not _NAME.fullmatch(name):
                problems.append(f"{where}: preset {row.name!r}: {what} {name!r} is not a ROS name (a letter, then "
                                "letters, digits, _)")
        if row.node in OTHER_NODES:
            problems.append(f"{where}: preset {row.name!r} names node {row.node!r}, one of the graph's other nodes")
        reserved = [name for name in (row.file_parameter, *(o.name for o in row.options)) if name in NODE_PARAMETERS]
        if reserved:
            problems.append(f"{where}: preset {row.name!r} declares {reserved}, which the controller node has "
                            f"already ({list(NODE_PARAMETERS)})")
        for option in row.options:
            if option.choices and option.default not in option.choices:
                problems.append(f"{where}: preset {row.name!r}: option {option.name!r} defaults to {option.default!r}, "
                                f"not one of {list(option.choices)}")
        if not isinstance(row.command_id, int) or isinstance(row.command_id, bool) or row.command_id < 0:
            problems.append(f"{where}: preset {row.name!r}: command_id must be an integer >= 0, got "
                            f"{row.command_id!r}")
        if row.name in by_name:
            problems.append(f"preset name {row.name!r} is registered twice: by {by_name[row.name][0]} and {where}")
        elif row.command_id in by_id:
            other_where, other = by_id[row.command_id]
            problems.append(f"{where}: preset {row.name!r} has command id {row.command_id}, which {other.name!r} "
                            f"({other_where}) has already; choose another")
        else:
            by_name[row.name], by_id[row.command_id] = (where, row), (where, row)
        if row.node in by_node:
            other_where, other = by_node[row.node]
            if (row.file_parameter, row.options) != (other.file_parameter, other.options):
                problems.append(f"{where}: preset {row.name!r} runs on node {row.node!r} with the parameters "
                                f"{_parameters(row)}, but {other.name!r} ({other_where}) declares {_parameters(other)} "
                                "there; presets of one node share its parameters")
        else:
            by_node[row.node] = (where, row)
    if problems:
        raise RegistryError(f"the controller presets of entry point group {ENTRY_POINT_GROUP!r} are inconsistent:\n  "
                            + "\n  ".join(problems))
    return {name: by_name[name][1] for name in sorted(by_name)}


def _parameters(row: ControllerPreset) -> list[str]:
    return [row.file_parameter, *(option.name for option in row.options)]


@functools.cache
def presets() -> Mapping[str, ControllerPreset]:
    """Return every registered preset by name, in name order (read once per process; see the module docstring).

    Raises
    ------
    RegistryError
        An entry point cannot be loaded or names no preset, or the rows are inconsistent (:func:`check`).
    """
    entries: list[tuple[str, ControllerPreset]] = []
    for point in metadata.entry_points(group=ENTRY_POINT_GROUP):
        where = f"'{point.name} = {point.value}'" + (f" of {point.dist.name}" if point.dist is not None else "")
        try:
            loaded = point.load()
        except Exception as error:  # any import error of another package's module: say whose it is
            raise RegistryError(f"entry point {where} of group {ENTRY_POINT_GROUP!r} cannot be loaded: "
                                f"{type(error).__name__}: {error}") from error
        entries += [(where, row) for row in _rows_of(loaded, where)]
    return check(entries)


def rows() -> tuple[ControllerPreset, ...]:
    """Return every registered preset, in name order."""
    return tuple(presets().values())


def preset(name: str) -> ControllerPreset:
    """Return the preset ``name``; raises :class:`RegistryError` listing the presets if there is none."""
    known = presets()
    if name not in known:
        raise RegistryError(f"unknown controller preset {name!r}; presets are {list(known)}")
    return known[name]


def node_presets(node: str) -> list[ControllerPreset]:
    """Return the presets that run on ``node``, in name order (the first is the node's default); [] for none."""
    return [row for row in presets().values() if row.node == node]
