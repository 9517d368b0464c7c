"""The wire codec: records round-trip exactly, fields are found by label in any order, bad labels are refused; and
the layering: the schema loads no ROS, the PLL node loads no python-control."""

from __future__ import annotations

import subprocess
import sys

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire

SAMPLE = io.Measurement(7, 3.5e-4, 12.5, 339.4, 13.0, 338.0, 339.0, 1e-4, 0.0, False)


def _message(label: str, data: list[float]) -> Float64MultiArray:
    message = Float64MultiArray()
    message.layout.dim = [MultiArrayDimension(label=label, size=len(data), stride=len(data))]
    message.data = data
    return message


def test_a_record_round_trips_bit_for_bit_with_an_int_step() -> None:
    decoded = wire.MEASUREMENT.decode(wire.MEASUREMENT.encode(SAMPLE))
    assert decoded == SAMPLE and type(decoded) is io.Measurement and type(decoded.step) is int


def test_fields_are_found_by_label_whatever_their_order() -> None:
    order = list(reversed(io.Command._fields))
    values = {"step": 4.0, "t": 2e-4, "v_inv": -12.0, "controller": 1.0}
    decoded = wire.COMMAND.decode(_message(",".join(order), [values[name] for name in order]))
    assert decoded == io.Command(4, 2e-4, -12.0, 1.0)


@pytest.mark.parametrize("step", [0, 1, 7, 2**31 + 5, 2**53])
def test_records_read_in_place_from_cdr_are_the_decoded_records(step: int) -> None:
    # The recorder stamps each raw message by its step without deserialising it; the step must be the decoder's,
    # exactly, for its own layout and, through the fallback, for a reordered label.
    cases = ((wire.MEASUREMENT, SAMPLE._replace(step=step)), (wire.COMMAND, io.Command(step, 1.0, 2.0, 3.0)))
    for layout, record in cases:
        data = serialize_message(layout.encode(record))
        assert layout.step_of(data) == layout.decode(layout.encode(record)).step == step
        decoded = layout.decode_raw(data)
        assert decoded == record and type(decoded.step) is int
    order = list(reversed(io.Command._fields))
    values = {"step": float(step), "t": 2e-4, "v_inv": -12.0, "controller": 1.0}
    reordered = serialize_message(_message(",".join(order), [values[name] for name in order]))
    assert wire.COMMAND.step_of(reordered) == step
    assert wire.COMMAND.decode_raw(reordered) == io.Command(step, 2e-4, -12.0, 1.0)
    with pytest.raises(io.LabelError):
        wire.COMMAND.step_of(serialize_message(_message("t,v_inv", [1.0, 2.0])))


def test_serialized_records_are_the_messages_rclpy_would_publish() -> None:
    # The nodes publish these bytes raw: they must deserialise to exactly the message encode() builds (so every
    # reader, rclpy or the bag, sees the same message) and read back in place to the record, whatever came before.
    cases = [(wire.MEASUREMENT, SAMPLE), (wire.MEASUREMENT, SAMPLE._replace(step=2**53, tripped=True, v_pcc=-1e300)),
             (wire.REFERENCE, io.Reference(3, 1.5e-4, -63.2, 6.1, 239.9, 60.01)),
             (wire.COMMAND, io.Command(4, 2e-4, 401.5, 1.0)), (wire.COMMAND, io.Command(5, 2.5e-4, -0.0, 0.0))]
    for layout, record in cases:
        data = layout.serialize(record)
        assert isinstance(data, bytes) and len(data) == len(serialize_message(layout.encode(record)))
        assert deserialize_message(data, Float64MultiArray) == layout.encode(record)
        assert layout.decode_raw(data) == record
    with pytest.raises(io.LabelError, match="3 values for the 4 fields"):
        wire.COMMAND.serialize((1, 0.0, 0.0))


def test_serialized_records_are_the_same_bytes_in_every_process() -> None:
    # rmw leaves CDR padding uninitialised; the template's is zeroed, so a composed and a separate run (or two
    # machines) publish, and record, identical bytes for identical records.
    script = ("from gfvsi_interfaces import wire; from gfvsi_interfaces import schema as io; "
              "print(wire.MEASUREMENT.serialize(io.Measurement(3, 1.5e-4, 1, 2, 3, 4, 5, 6, 7, False)).hex(), "
              "wire.REFERENCE.serialize(io.Reference(3, 1.5e-4, 1, 2, 3, 4)).hex(), "
              "wire.COMMAND.serialize(io.Command(3, 1.5e-4, 1, 0)).hex())")
    outputs = {subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
               for _ in range(2)}
    here = " ".join(layout.serialize(record).hex() for layout, record in (
        (wire.MEASUREMENT, io.Measurement(3, 1.5e-4, 1, 2, 3, 4, 5, 6, 7, False)),
        (wire.REFERENCE, io.Reference(3, 1.5e-4, 1, 2, 3, 4)), (wire.COMMAND, io.Command(3, 1.5e-4, 1, 0))))
    assert outputs == {here + "\n"}


@pytest.mark.parametrize(("label", "data", "problem"), [
    ("step,t,v_inv", [0.0, 0.0, 0.0], "missing fields \\['controller'\\]"),
    ("step,t,v_inv,controller,extra", [0.0] * 5, "unknown fields \\['extra'\\]"),
    ("step,t,v_inv,controller", [0.0] * 3, "holds 3 values"),
])
def test_a_wrong_label_is_refused_and_named(label: str, data: list[float], problem: str) -> None:
    with pytest.raises(io.LabelError, match=problem):
        wire.COMMAND.decode(_message(label, data))


def test_topic_names_are_relative_so_a_namespace_moves_the_graph() -> None:
    topics = [io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC, io.STATUS_TOPIC, io.TRIP_TOPIC,
              io.RECORDER_STATUS_TOPIC]
    assert all(not topic.startswith("/") for topic in topics)


@pytest.mark.parametrize(("module", "absent"), [
    ("gfvsi_interfaces.schema", "rclpy"),
    ("pll_refgen.refgen_node", "control"),
    ("gfvsi_common.config", "rclpy"),
    ("gfvsi_common.controller", "rclpy"),  # the protocol and the registry are ROS-free
    ("gfvsi_common.registry", "rclpy"),
    # python-control takes ~1 s to load: the plant and controller nodes and the runner start without it
    ("inverter_plant.plant_node", "control"),
    ("gfvsi_bringup.controller_node", "control"),
    ("gfvsi_bringup.runner", "control"),
])
def test_importing_a_module_does_not_load_what_it_does_not_need(module: str, absent: str) -> None:
    code = f"import sys, {module}; print({absent!r} in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
