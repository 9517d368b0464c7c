"""Parameter descriptors of the gfvsi nodes: type, description, read-only, and the static range rclpy enforces.

rclpy checks a descriptor's ``floating_point_range`` / ``integer_range`` before any of the node's callbacks, both
for a value given at start-up (``-p``, ``--params-file``) and for a later set, so a node's own callbacks only do
what a static range cannot: open bounds, finiteness, checks across parameters. A bound missing on one side is the
largest finite value, which also keeps infinity out.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

__all__ = ["FLOAT_MAX", "INT_MAX", "describe", "float_range", "integer_range"]

FLOAT_MAX = sys.float_info.max
INT_MAX = 2**63 - 1  # parameters are int64


def float_range(low: float, high: float = FLOAT_MAX) -> FloatingPointRange:
    """Return the closed range ``[low, high]`` (no step)."""
    return FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)


def integer_range(low: int, high: int = INT_MAX) -> IntegerRange:
    """Return the closed range ``[low, high]`` of every integer in it."""
    return IntegerRange(from_value=low, to_value=high, step=1)


def describe(kind: int, description: str, *, read_only: bool = False,
             value_range: FloatingPointRange | IntegerRange | None = None) -> ParameterDescriptor:
    """Return a descriptor of ``kind`` (a ``ParameterType``) with its range, if any, in the field of its type."""
    descriptor = ParameterDescriptor(type=kind, description=description, read_only=read_only)
    if isinstance(value_range, FloatingPointRange):
        descriptor.floating_point_range = [value_range]
    elif isinstance(value_range, IntegerRange):
        descriptor.integer_range = [value_range]
    return descriptor
