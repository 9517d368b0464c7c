"""Topics, field labels and QoS of the gfvsi graph, and the labelled-array codec.

Every per-step message is a ``std_msgs/Float64MultiArray`` whose ``layout.dim[0].label`` lists its field names,
comma-separated, the first two always ``step`` and ``t``. Readers find fields by label and refuse unknown labels.
"""

from __future__ import annotations

from array import array
from collections.abc import Sequence

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .simulator import MEASUREMENT_FIELDS

MEASUREMENT_TOPIC = "/inverter/measurement"
REFERENCE_TOPIC = "/inverter/current_reference"
COMMAND_TOPIC = "/inverter/voltage_command"
STATUS_TOPIC = "/inverter/sim_status"
TRIP_TOPIC = "/inverter/trip_reason"

REFERENCE_FIELDS = ("step", "t", "i_ref", "theta", "v_rms", "freq")
COMMAND_FIELDS = ("step", "t", "v_inv", "controller")
STATUS_FIELDS = ("step", "t", "held", "tripped", "steps_per_s")

# The ``controller`` field of a command: which preset computed it (hinf_controller / pr_baseline presets).
CONTROLLER_IDS = {"hinf": 0.0, "pr": 1.0, "hinf_paper": 2.0, "pr_paper": 3.0}

# Per-step topics: nothing may be dropped (the recorder counts them against the plant's steps).
STEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)
# Status and trip reason: the latest value reaches a late joiner.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


class LabelError(ValueError):
    """A labelled array does not carry the expected fields."""


class Layout:
    """A fixed field list: encodes values into a reusable message and decodes messages by label.

    Parameters
    ----------
    fields : sequence of str
        Field names; the first two must be ``step`` and ``t``.
    """

    def __init__(self, fields: Sequence[str]) -> None:
        if tuple(fields[:2]) != ("step", "t"):
            raise ValueError(f"the first fields must be 'step', 't', got {tuple(fields[:2])}")
        self.fields = tuple(fields)
        self.label = ",".join(self.fields)
        self._message = Float64MultiArray()
        self._message.layout.dim = [MultiArrayDimension(label=self.label, size=len(fields), stride=len(fields))]

    def encode(self, values: Sequence[float]) -> Float64MultiArray:
        """The message holding ``values`` (in field order). The same object is reused: publish it before the next
        call."""
        if len(values) != len(self.fields):
            raise LabelError(f"{len(values)} values for the {len(self.fields)} fields {self.label}")
        self._message.data = array("d", values)
        return self._message

    def decode(self, message: Float64MultiArray) -> tuple[float, ...]:
        """The values in this layout's field order, found by label.

        Raises
        ------
        LabelError
            If the message has no label, a field is missing, or it carries a field this layout does not know.
        """
        dims = message.layout.dim
        if not dims:
            raise LabelError(f"message has no layout label; expected fields {self.label}")
        label = dims[0].label
        data = message.data
        if label == self.label:
            if len(data) != len(self.fields):
                raise LabelError(f"message labelled {label!r} holds {len(data)} values")
            return tuple(data)
        names = label.split(",")
        unknown = sorted(set(names) - set(self.fields))
        missing = [name for name in self.fields if name not in names]
        if unknown or missing:
            raise LabelError(f"message labelled {label!r}: unknown fields {unknown}, missing fields {missing}")
        if len(data) != len(names):
            raise LabelError(f"message labelled {label!r} holds {len(data)} values")
        position = {name: i for i, name in enumerate(names)}
        return tuple(data[position[name]] for name in self.fields)


MEASUREMENT = Layout(MEASUREMENT_FIELDS)
REFERENCE = Layout(REFERENCE_FIELDS)
COMMAND = Layout(COMMAND_FIELDS)
STATUS = Layout(STATUS_FIELDS)
