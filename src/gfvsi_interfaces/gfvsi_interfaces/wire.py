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
        # Where rclpy's serialisation of this layout puts the label, and how long its messages are: a message of
        # that length with that label there holds this layout's values as its last bytes, little-endian float64
        # (CDR_LE). Padding bytes are not compared: rmw leaves them uninitialised.
        self._message.data = array("d", [0.0] * len(self.fields))
        cdr = serialize_message(self._message)
        self._cdr_header = cdr[:4]
        self._cdr_label = self.label.encode()
        self._cdr_label_at = cdr.index(self._cdr_label)
        self._cdr_size = len(cdr)
        self._cdr_values_at = len(cdr) - 8 * len(self.fields)
        self._values = struct.Struct(f"<{len(self.fields)}d")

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


    def _in_place(self, data: bytes) -> bool:
        at = self._cdr_label_at
        return (len(data) == self._cdr_size and data.startswith(self._cdr_header)
                and data[at:at + len(self._cdr_label)] == self._cdr_label)

    def decode_raw(self, data: bytes) -> R:
        """Return the record a CDR-serialised message holds (a subscription with ``raw=True`` hands those over).

        A message of exactly this layout is read in place, without building the rclpy message; any other is
        deserialised and decoded by label (:meth:`decode`). Raises :class:`LabelError` as :meth:`decode` does.
        """
        if self._in_place(data):
            values = list(self._values.unpack_from(data, self._cdr_values_at))
            values[0] = int(values[0])
            return self.record._make(values)
        return self.decode(deserialize_message(data, Float64MultiArray))

    def step_of(self, data: bytes) -> int:
        """Return the ``step`` of a CDR-serialised message (e.g. one a recorder took raw).

        A message of exactly this layout (its length, header and label where this layout's serialisation has them)
        is read in place; any other is deserialised and decoded by label (:meth:`decode`), which raises
        :class:`LabelError` if it has no ``step``.
        """
        if self._in_place(data):
            return round(struct.unpack_from("<d", data, self._cdr_values_at)[0])
        return self.decode(deserialize_message(data, Float64MultiArray)).step


MEASUREMENT = Layout(Measurement)
REFERENCE = Layout(Reference)
COMMAND = Layout(Command)
STATUS = Layout(Status)
RECORDER_STATUS = Layout(RecorderStatus)
