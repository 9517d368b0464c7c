"""Which inverter a design or gains file was made for: a stamp of the plant, and the check against a system file.

A controller is designed for one inverter: its sampling period, grid frequency, filter, dc bus and ratings. A file
made for one inverter and run on another runs without error and regulates badly (Table I's PR gains on a 5 kVA,
50 Hz unit gave 81-174 % tracking error). So the design tools write the stamp of the plant into the file
(:func:`plant_stamp`: a digest of the inverter's values and the main ones in clear), and the loaders refuse the file
on another plant (:func:`check_made_for`). The grid (the Thevenin box, its harmonics) and the protection are not the
inverter's: a design is for a box of grids, which its ``design_box`` says and the runner warns about.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

from gfvsi_common.config import ParameterError

from .parameters import SystemParameters

__all__ = ["IDENTITY_KEYS", "PlantMismatch", "check_made_for", "plant_digest", "plant_stamp", "unstamped"]

#: The system file's keys that make an inverter what a controller is designed for (units in the key names; v_rms V,
#: s_rated VA, v_dc V). A stamp writes these in clear besides the digest of them all.
IDENTITY_KEYS = ("f_sw_hz", "f0_hz", "v_rms", "s_rated", "v_dc", "l_f_h", "c_f_f", "l_g_h", "r_f_ohm", "r_g_ohm")


class PlantMismatch(ParameterError):
    """A design or gains file was made for another inverter than the system it is run on."""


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
