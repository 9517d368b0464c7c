"""The records of :mod:`gfvsi_interfaces.schema` on the wire: QoS profiles and the labelled-array codec (rclpy)."""

from __future__ import annotations

import struct
from array import array
from typing import Generic, TypeVar

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .cdr import array_layout
from .schema import Command, LabelError, Measurement, RecorderStatus, Reference, Status, reorder

__all__ = ["CLOCK_QOS", "COMMAND", "LATCHED_QOS", "MEASUREMENT", "RECORDER_STATUS", "REFERENCE", "STATUS", "STEP_QOS",
           "Layout"]

# Per-step topics: nothing may be dropped (the recorder counts them against the plant's steps).
STEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)
# The simulated clock (one message every clock_period_steps): reliable with room for 100 in the writer's history,
# so a reader that stalls for a moment, or a sample resent on UDP after newer ones, loses none (a depth of 10 lost
# 2 of 100 clocks in the recorder's bag under a loaded test run).
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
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
        self.record: type[R] = record
        self.fields: tuple[str, ...] = record._fields
        self.label = ",".join(self.fields)
        self._message = Float64MultiArray()
        self._message.layout.dim = [
            MultiArrayDimension(label=self.label, size=len(self.fields), stride=len(self.fields))
        ]
        # Where the serialisation of this layout puts the label, and how long its messages are (.cdr, which the bag
        # analysis reads by too, checked here against rclpy's): a message of that length with that label there
        # holds this layout's values as its last bytes, little-endian float64 (CDR_LE). Padding bytes are not
        # compared: rmw leaves them uninitialised.
        self._message.data = array("d", [0.0] * len(self.fields))
        cdr = serialize_message(self._message)
        self.cdr_layout = array_layout(self.label, len(self.fields))
        if not (len(cdr) == self.cdr_layout.size
                and all(cdr[at:at + len(part)] == part for at, part in self.cdr_layout.signature)):
            raise RuntimeError(f"rclpy serialises {self.label!r} other than gfvsi_interfaces.cdr says")
        self._cdr_header = cdr[:4]
        self._cdr_label = self.label.encode()
        self._cdr_label_at = cdr.index(self._cdr_label)
        self._cdr_label_end = self._cdr_label_at + len(self._cdr_label)
        self._cdr_size = self.cdr_layout.size
        self._cdr_values_at = self.cdr_layout.values_at
        self._values = struct.Struct(f"<{len(self.fields)}d")
        self._step = struct.Struct("<d")
        self._cdr_template = _zero_padding(cdr, self._message, self._cdr_label_at, self._cdr_label,
                                           self._cdr_values_at)

    def encode(self, record: R) -> Float64MultiArray:
        """Return the message holding ``record``.

        The same message object is reused on every call: publish it before the next call.
        """
        if len(record) != len(self.fields):
            raise LabelError(f"{len(record)} values for the {len(self.fields)} fields {self.label}")
        self._message.data = array("d", record)
        return self._message

    def serialize(self, record: R) -> bytes:
        """Return the CDR bytes of the message holding ``record``, ready for ``publish`` (rclpy publishes bytes raw).

        rclpy's own serialisation of this layout with the values written in place: the same bytes a message object
        would be serialised to (the padding aside), without building and converting one (~8 us a message here).
        """
        if len(record) != len(self.fields):
            raise LabelError(f"{len(record)} values for the {len(self.fields)} fields {self.label}")
        self._values.pack_into(self._cdr_template, self._cdr_values_at, *record)
        return bytes(self._cdr_template)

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
        return (len(data) == self._cdr_size and data[self._cdr_label_at:self._cdr_label_end] == self._cdr_label
                and data.startswith(self._cdr_header))

    def decode_raw(self, data: bytes) -> R:
        """Return the record a CDR-serialised message holds (a subscription with ``raw=True`` hands those over).

        A message of exactly this layout is read in place, without building the rclpy message; any other is
        deserialised and decoded by label (:meth:`decode`). Raises :class:`LabelError` as :meth:`decode` does.
        """
        if self._in_place(data):
            values: tuple[float, ...] = self._values.unpack_from(data, self._cdr_values_at)
            return self.record._make((int(values[0]), *values[1:]))
        return self.decode(deserialize_message(data, Float64MultiArray))

    def step_of(self, data: bytes) -> int:
        """Return the ``step`` of a CDR-serialised message (e.g. one a recorder took raw).

        A message of exactly this layout (its length, header and label where this layout's serialisation has them)
        is read in place; any other is deserialised and decoded by label (:meth:`decode`), which raises
        :class:`LabelError` if it has no ``step``.
        """
        if self._in_place(data):
            step: float = self._step.unpack_from(data, self._cdr_values_at)[0]
            return round(step)
        return self.decode(deserialize_message(data, Float64MultiArray)).step


def _zero_padding(cdr: bytes, message: Float64MultiArray, label_at: int, label: bytes, values_at: int) -> bytearray:
    """Return ``cdr`` (one labelled dimension) with its two alignment gaps set to zero.

    rmw leaves padding uninitialised, so two processes would otherwise publish different bytes for equal messages
    (and record different bags). CDR aligns to the payload's start, after the 4-byte encapsulation header: after the
    label's terminating NUL up to 4 bytes for the dimension's ``size`` and ``stride`` and the array's
    ``data_offset`` and length (four uint32), and after those up to 8 bytes for the float64 values.
    """
    template = bytearray(cdr)
    label_end = label_at + len(label) + 1
    uint32s_at = 4 + -(-(label_end - 4) // 4) * 4
    gaps = (range(label_end, uint32s_at), range(uint32s_at + 16, values_at))
    if not 0 <= values_at - (uint32s_at + 16) < 8:
        raise RuntimeError(f"unexpected CDR layout for {label.decode()!r}: values at byte {values_at}")
    for gap in gaps:
        for i in gap:
            template[i] = 0
    if deserialize_message(bytes(template), Float64MultiArray) != message:
        raise RuntimeError(f"zeroing the CDR padding of {label.decode()!r} changed the message")
    return template


MEASUREMENT = Layout(Measurement)
REFERENCE = Layout(Reference)
COMMAND = Layout(Command)
STATUS = Layout(Status)
RECORDER_STATUS = Layout(RecorderStatus)
