"""Which inverter a design or gains file was made for: a stamp of the plant, and the check against a system file.

A controller is designed for one inverter: its sampling period, grid frequency, filter, dc bus and ratings. A file
made for one inverter and run on another runs without error and regulates badly (Table I's PR gains on a 5 kVA,
50 Hz unit gave 81-174 % tracking error). So the design tools write the stamp of the plant into the file
(:func:`plant_stamp`: a digest of the inverter's values and the main ones in clear), and the loaders refuse the file
on another plant (:func:`check_made_for`). The grid (the Thevenin box, its harmonics) and the protection are not the
inverter's: a design is for a box of grids, which its ``design_box`` says and the runner warns about.

A preset's file is found per inverter (:func:`file_for_system`): a system file's own designs lie in the folder beside
it named as its stem (``my_inverter.yaml`` -> ``my_inverter/hinf_design.yaml``); a system with the identity of a
shipped one (a copy, such as a run's ``system.yaml``, or a shipped sensor profile) takes that one's; Table I's are
the packages' own ``config/`` files.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from gfvsi_common.config import ParameterError

from .parameters import SystemParameters, default_parameters_path, load_parameters

__all__ = ["IDENTITY_KEYS", "NoFileForSystem", "PlantMismatch", "check_made_for", "file_for_system", "plant_digest",
           "plant_stamp", "system_folder", "unstamped"]

#: The system file's keys that make an inverter what a controller is designed for (units in the key names; v_rms V,
#: s_rated VA, v_dc V). A stamp writes these in clear besides the digest of them all.
IDENTITY_KEYS = ("f_sw_hz", "f0_hz", "v_rms", "s_rated", "v_dc", "l_f_h", "c_f_f", "l_g_h", "r_f_ohm", "r_g_ohm")


class PlantMismatch(ParameterError):
    """A design or gains file was made for another inverter than the system it is run on."""


class NoFileForSystem(ParameterError):
    """No file of a preset is found for an inverter; the message names where it was looked for and how to make one."""


def _values(params: SystemParameters) -> dict[str, float]:
    dumped = params.model_dump(by_alias=True)
    return {key: float(dumped[key]) for key in IDENTITY_KEYS}


def plant_digest(params: SystemParameters) -> str:
    """Return a short digest (16 hex digits of SHA-256) of the inverter's :data:`IDENTITY_KEYS` values.

    The values are hashed by ``repr``, so the digest changes with any value and not with the file's comments,
    key order or number spelling (``2e-3`` and ``0.002`` are one value).
    """
    text = json.dumps({key: repr(value) for key, value in _values(params).items()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def plant_stamp(params: SystemParameters) -> dict[str, Any]:
    """Return the stamp a design tool writes into its file: ``digest`` and the :data:`IDENTITY_KEYS` values."""
    return {"digest": plant_digest(params), **_values(params)}


def unstamped(where: str) -> str:
    """Return the warning for a file that records no plant: it cannot be checked."""
    return (f"{where} records no plant ('plant' key), so it cannot be checked to be made for this inverter; its "
            "design tool writes one")


def check_made_for(stamp: Mapping[str, Any] | None, params: SystemParameters, where: str) -> str | None:
    """Check that a file's ``plant`` stamp is that of ``params``; return a warning if the file has none.

    Parameters
    ----------
    stamp : mapping or None
        The file's ``plant`` key (as :func:`plant_stamp` wrote it), or None if the file has none.
    params : SystemParameters
        The system the file is about to run on.
    where : str
        The file, first in the message.

    Returns
    -------
    str or None
        None when the stamp matches; a one-line warning when the file records no plant (made before files did, or
        by hand): it cannot be checked.

    Raises
    ------
    PlantMismatch
        If the stamp is another inverter's: one line naming the values that differ.
    """
    if stamp is None:
        return unstamped(where)
    if str(stamp.get("digest")) == plant_digest(params):
        return None
    ours = _values(params)
    differ = [f"{key} {stamp[key]:g} (here {ours[key]:g})" for key in IDENTITY_KEYS
              if isinstance(stamp.get(key), int | float) and not math.isclose(float(stamp[key]), ours[key],
                                                                               rel_tol=1e-12)]
    which = ", ".join(differ) if differ else f"digest {stamp.get('digest')!r}, here {plant_digest(params)!r}"
    raise PlantMismatch(f"{where} was made for another inverter: {which}; design one for this system file "
                        "(hinf_tune / hinf_design / pr_design --system FILE) and give it to the controller")


def system_folder(system: str | Path) -> Path:
    """Return the folder of a system file's own design and gains files: beside it, named as its stem."""
    return Path(system).with_suffix("")


def file_for_system(table_i_file: Path, name: str, system: str | Path | SystemParameters | None,
                    make: Callable[[str, Path], str]) -> Path:
    """Return the file ``name`` of a preset made for the inverter ``system``; one search for every package.

    Parameters
    ----------
    table_i_file : Path
        The package's own file of the preset, made for the shipped Table I system.
    name : str
        The file's name in a system's folder (:func:`system_folder`), e.g. ``hinf_design.yaml``.
    system : path, SystemParameters or None
        The inverter's system file (or its parameters, when no file is at hand); None: the shipped Table I.
    make : callable
        ``make(system, target)`` returns the command that makes the file (``system`` as the user would name it).

    The search, first found wins: None is Table I; a system file's own folder; then the shipped system files
    (``inverter_plant/config/system*.yaml``) of the same identity (:func:`plant_digest`): Table I's is
    ``table_i_file``, another's lies in its folder. The file found is then checked by its loader: a file beside a
    system stamped for another inverter is refused there (:func:`check_made_for`).

    Raises
    ------
    NoFileForSystem
        One line naming the system, the file looked for and the command that makes it.
    ParameterError
        If ``system`` is a file that cannot be read as a system file.
    """
    if system is None:
        return table_i_file
    own = None
    if isinstance(system, SystemParameters):
        params = system
    else:
        own = system_folder(system) / name
        if own.is_file():
            return own
        params = load_parameters(system)
    digest = plant_digest(params)
    table_i = default_parameters_path()
    for shipped in sorted(table_i.parent.glob("system*.yaml")):
        if plant_digest(load_parameters(shipped)) != digest:
            continue
        found = table_i_file if shipped == table_i else system_folder(shipped) / name
        if found.is_file():
            return found
    if own is None:
        raise NoFileForSystem(f"no {name} is shipped for this inverter (digest {digest}); give its system file, "
                              f"with the file in the folder beside it")
    raise NoFileForSystem(f"{system} has no {name} (looked for {own}); make it: {make(str(system), own)}")
