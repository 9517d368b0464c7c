"""The records of :mod:`gfvsi_interfaces.schema` on the wire: QoS profiles and the labelled-array codec (rclpy)."""

from __future__ import annotations

import struct
from array import array
from typing import Generic, TypeVar

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .schema import Command, LabelError, Measurement, RecorderStatus, Reference, Status, reorder

__all__ = ["COMMAND", "LATCHED_QOS", "MEASUREMENT", "RECORDER_STATUS", "REFERENCE", "STATUS", "STEP_QOS", "Layout"]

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

R = TypeVar("R", Measurement, Reference, Command, Status, RecorderStatus)


class Layout(Generic[R]):
    """One record type on a labelled ``Float64MultiArray``: encodes into a reusable message, decodes by label.

    Parameters
    ----------
    record : type
        A record of :mod:`gfvsi_interfaces.schema`; its fields are the label, ``step`` is decoded as int.
    """

    def __init__(self, record: type[R]) -> None:
        self.record = record
        self.fields: tuple[str, ...] = record._fields
        self.label = ",".join(self.fields)
        self._message = Float64MultiArray()
        self._message.layout.dim = [
            MultiArrayDimension(label=self.label, size=len(self.fields), stride=len(self.fields))
        ]
        # The CDR of this layout's messages up to the values: the same bytes in every message (rclpy's
        # serialisation of the layout), followed by the values as little-endian float64 (CDR_LE header).
        self._message.data = array("d", [0.0] * len(self.fields))
        cdr = serialize_message(self._message)
        self._cdr_prefix = cdr[:len(cdr) - 8 * len(self.fields)]
        self._cdr_size = len(cdr)

    def encode(self, record: R) -> Float64MultiArray:
        """Return the message holding ``record``.

        The same message object is reused on every call: publish it before the next call.
        """
        if len(record) != len(self.fields):
            raise LabelError(f"{len(record)} values for the {len(self.fields)} fields {self.label}")
        self._message.data = array("d", record)
        return self._message

    def decode(self, message: Float64MultiArray) -> R:
        """Return the record a message holds, its fields found by label.

        Raises
        ------
        LabelError
            If the message has no label, a field is missing, or it carries a field this layout does not know.
        """
        dims = message.layout.dim
        if not dims:
            raise LabelError(f"message has no layout label; expected fields {self.label}")
        label, data = dims[0].label, message.data
        if label == self.label and len(data) == len(self.fields):
            values = list(data)
        else:
            values = reorder(label, data, self.fields)
        values[0] = int(values[0])
        return self.record._make(values)


    def step_of(self, data: bytes) -> int:
        """Return the ``step`` of a CDR-serialised message (e.g. one a recorder took raw).

        A message of exactly this layout is read in place (its bytes start with the layout's own serialisation,
        the values follow); any other is deserialised and decoded by label (:meth:`decode`), which raises
        :class:`LabelError` if it has no ``step``.
        """
        if len(data) == self._cdr_size and data.startswith(self._cdr_prefix):
            return round(struct.unpack_from("<d", data, len(self._cdr_prefix))[0])
        return self.decode(deserialize_message(data, Float64MultiArray)).step


MEASUREMENT = Layout(Measurement)
REFERENCE = Layout(Reference)
COMMAND = Layout(Command)
STATUS = Layout(Status)
RECORDER_STATUS = Layout(RecorderStatus)
