"""The wire schema of the gfvsi graph, ROS-free: node and topic names, field labels and the typed records.

Every per-step message is a ``std_msgs/Float64MultiArray`` whose ``layout.dim[0].label`` lists its field names,
comma-separated, the first two always ``step`` and ``t``. Readers find fields by label (:func:`reorder`) and refuse
unknown labels. :mod:`gfvsi_interfaces.wire` puts these records on the wire with rclpy; the bag analysis reads the
same labels with rosbags, without rclpy.

Topic names are relative: ``--ros-args -r __ns:=/inv1`` moves a whole graph, so several inverters share a domain.
The simulated clock is relative too (:data:`CLOCK_TOPIC`): each graph has its own simulated time.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

__all__ = [
    "CLOCK_TOPIC",
    "COMMAND_TOPIC",
    "FIELD_UNITS",
    "MEASUREMENT_TOPIC",
    "PLANT_NODE",
    "RECORDER_NODE",
    "RECORDER_STATUS_TOPIC",
    "REFERENCE_TOPIC",
    "REFGEN_NODE",
    "STARTUP_FAILED",
    "STATUS_TOPIC",
    "TRIP_TOPIC",
    "Command",
    "LabelError",
    "Measurement",
    "RecorderStatus",
    "Reference",
    "Status",
    "reorder",
    "sim_time_ns",
]

# Node names: parameters are set through them (scenario events, the runner), so they are part of the interface. The
# controller nodes' names are their presets' (gfvsi_common.registry: hinf_controller, pr_baseline, ...).
PLANT_NODE = "inverter_plant"
REFGEN_NODE = "pll_refgen"
RECORDER_NODE = "bag_recorder"

MEASUREMENT_TOPIC = "inverter/measurement"
REFERENCE_TOPIC = "inverter/current_reference"
COMMAND_TOPIC = "inverter/voltage_command"
STATUS_TOPIC = "inverter/sim_status"
TRIP_TOPIC = "inverter/trip_reason"
# How the plant's trip_reason begins when it stopped before the first voltage command came (not a trip: the
# bridge never ran); a watchdog trip's begins with "watchdog".
STARTUP_FAILED = "start-up failed"
RECORDER_STATUS_TOPIC = "recorder/status"
# The plant's simulated time: the conventional /clock in the root namespace, but /inv1/clock in /inv1, since two
# graphs in one domain each run their own time and one /clock would interleave both. A use_sim_time node of a
# namespaced graph takes it with -r /clock:=/inv1/clock.
CLOCK_TOPIC = "clock"


class Measurement(NamedTuple):
    """The samples of one control step (``inverter/measurement``), SI units.

    Attributes: ``step`` (control step k), ``t`` (s, t_k), ``i_inv`` (A, injected current, grid-side inductor),
    ``v_pcc`` (V, point of common coupling), ``i_l`` (A, bridge-side inductor), ``v_c`` (V, filter capacitor), ``v_th``
    (V, Thevenin emf), ``l_th`` (H) and ``r_th`` (ohm) in force, ``tripped`` (the bridge is off). A controller sees
    only the sensed part (:class:`gfvsi_common.controller.Sensed`), the recorder and the analysis the ground truth too
    (:class:`gfvsi_common.controller.GroundTruth`).
    """

    step: int
    t: float
    i_inv: float
    v_pcc: float
    i_l: float
    v_c: float
    v_th: float
    l_th: float
    r_th: float
    tripped: bool


class Reference(NamedTuple):
    """The current reference for a step (``inverter/current_reference``).

    Attributes: ``step``, ``t`` (s), ``i_ref`` (A, instantaneous), ``theta`` (rad, PLL phase), ``v_rms`` (V, PLL
    amplitude estimate / sqrt 2), ``freq`` (Hz, PLL frequency).
    """

    step: int
    t: float
    i_ref: float
    theta: float
    v_rms: float
    freq: float


class Command(NamedTuple):
    """The bridge voltage command computed from the samples of ``step`` (``inverter/voltage_command``).

    Attributes: ``step``, ``t`` (s), ``v_inv`` (V), ``controller`` (the preset's
    ``command_id``, :mod:`gfvsi_common.registry`).
    """

    step: int
    t: float
    v_inv: float
    controller: float


class Status(NamedTuple):
    """Where the plant is (``inverter/sim_status``, latched).

    Attributes: ``step`` (next step to integrate), ``t`` (s), ``held`` (1 while the gate holds it), ``tripped``
    (1 after a trip), ``steps_per_s`` (wall-clock rate).
    """

    step: int
    t: float
    held: float
    tripped: float
    steps_per_s: float


class RecorderStatus(NamedTuple):
    """What the bag recorder holds (``recorder/status``, latched).

    Attributes: ``step``, ``t`` (s) of the last measurement recorded (-1, NaN before the first); the message count
    of every recorded topic; then how many publishers each per-step topic has matched (a runner waits for these
    before it releases the plant).
    """

    step: int
    t: float
    measurement: float
    reference: float
    command: float
    sim_status: float
    trip_reason: float
    clock: float
    rosout: float
    measurement_publishers: float
    reference_publishers: float
    command_publishers: float


#: SI unit of every field of the labelled records, by label ("" for counts, indices and flags); the README's topic
#: table shows them (``test_wire_schema`` checks that it shows these).
FIELD_UNITS: dict[str, str] = {
    "step": "", "t": "s", "i_inv": "A", "v_pcc": "V", "i_l": "A", "v_c": "V", "v_th": "V", "l_th": "H", "r_th": "Ω",
    "tripped": "", "i_ref": "A", "theta": "rad", "v_rms": "V", "freq": "Hz", "v_inv": "V", "controller": "",
    "held": "", "steps_per_s": "1/s",
}


def sim_time_ns(step: int, ts: float) -> int:
    """Return the simulated time of control step ``step``, ns from step 0 (the ``clock`` topic's origin).

    The plant's ``clock`` and the recorder's bag timestamps both count this way, so a bag plotted by its timestamps
    shows the simulation's time axis: t_k + warm-up = k Ts.

    Parameters
    ----------
    step : int
        Control step k (>= 0).
    ts : float
        Control period Ts, s.

    Returns
    -------
    int
        ``round(k Ts 1e9)``, ns.
    """
    return round(step * ts * 1e9)


class LabelError(ValueError):
    """A labelled array does not carry the expected fields."""


def reorder(label: str, data: Sequence[float], fields: Sequence[str]) -> list[float]:
    """Return the values of ``data`` (labelled ``label``, comma-separated names) in the order of ``fields``.

    Raises
    ------
    LabelError
        If a field is missing, the label names a field ``fields`` does not have, or the sizes disagree.
    """
    names = label.split(",") if label else []
    unknown = sorted(set(names) - set(fields))
    missing = [name for name in fields if name not in names]
    if unknown or missing:
        raise LabelError(f"message labelled {label!r}: unknown fields {unknown}, missing fields {missing}")
    if len(data) != len(names):
        raise LabelError(f"message labelled {label!r} holds {len(data)} values")
    position = {name: i for i, name in enumerate(names)}
    return [data[position[name]] for name in fields]
