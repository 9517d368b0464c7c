"""Where a labelled ``std_msgs/Float64MultiArray`` keeps its bytes in CDR, ROS-free.

A per-step message (:mod:`.schema`) has one dimension whose label lists its fields and as many float64 values as
fields, so its serialisation (CDR little-endian, the encoding rclpy and rosbags write) has a fixed layout given by
the label and the field count alone: the 4-byte encapsulation header, the dimension count, the label as a
length-prefixed NUL-terminated string, the dimension's ``size`` and ``stride``, ``data_offset``, the value count,
and the values aligned to 8 bytes from the payload's start (byte 4). :mod:`.wire` checks this against rclpy's own
serialisation; the bag analysis reads recorded messages of this layout in place, many at once.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CDR_LE", "ArrayLayout", "array_layout"]

#: The encapsulation header of little-endian plain CDR.
CDR_LE = b"\x00\x01\x00\x00"
_PAYLOAD_AT = len(CDR_LE)  # CDR aligns relative to the payload, which follows the header


def _align(offset: int, size: int) -> int:
    """Return ``offset`` (a byte of the message) moved up to the next multiple of ``size`` from the payload start."""
    return _PAYLOAD_AT + -(-(offset - _PAYLOAD_AT) // size) * size


@dataclass(frozen=True)
class ArrayLayout:
    """The CDR layout of one labelled array: total size, and the bytes that identify it.

    Attributes
    ----------
    label : str
        ``layout.dim[0].label``.
    n_values : int
        Number of float64 values (the fields of the label).
    size : int
        Bytes of the serialised message.
    values_at : int
        Byte where the values start (little-endian float64, to the end of the message).
    signature : tuple of (int, bytes)
        ``(offset, bytes)`` pieces that every message of this layout holds: the header, the dimension count, the
        label's length prefix, the label with its NUL, and the value count. The padding bytes (rmw leaves them
        uninitialised) and ``size``, ``stride`` and ``data_offset`` (which no reader here uses) are left out.
    """

    label: str
    n_values: int
    size: int
    values_at: int
    signature: tuple[tuple[int, bytes], ...]


def array_layout(label: str, n_values: int) -> ArrayLayout:
    """Return the CDR layout of a ``Float64MultiArray`` of one dimension labelled ``label``, ``n_values`` values."""
    text = label.encode()
    label_at = 12  # header, dimension count (uint32), label length (uint32)
    uint32s_at = _align(label_at + len(text) + 1, 4)  # size, stride, data_offset, value count
    values_at = _align(uint32s_at + 16, 8)
    signature = (
        (0, CDR_LE + (1).to_bytes(4, "little") + (len(text) + 1).to_bytes(4, "little") + text + b"\x00"),
        (uint32s_at + 12, n_values.to_bytes(4, "little")),
    )
    return ArrayLayout(label, n_values, values_at + 8 * n_values, values_at, signature)
