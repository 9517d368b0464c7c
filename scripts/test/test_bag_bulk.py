"""The bulk MCAP reader gives what rosbags' per-message deserialisation gives, bit for bit, and falls back to it."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from gfvsi_interfaces import wire
from gfvsi_interfaces.cdr import array_layout
from gfvsi_interfaces.schema import Measurement
from gfvsi_tools.analysis.bag_reader import ARRAY_TYPE, read_topics
from gfvsi_tools.tables import read_run as read_tables

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
N = 400
#: Values whose bits a decoder could change: signed zero, infinities, a NaN with a payload, subnormals, extremes.
SPECIAL = np.array([-0.0, np.inf, -np.inf, np.frombuffer(b"\x01\x00\x00\x00\x00\x00\xf8\x7f", "<f8")[0],
                    5e-324, -2.2e-308, 1.7976931348623157e308])


def _array(label: str, values: np.ndarray) -> bytes:
    types = TYPESTORE.types
    dim = types["std_msgs/msg/MultiArrayDimension"](label=label, size=values.size, stride=values.size)
    msg = types[ARRAY_TYPE](layout=types["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0), data=values)
    return TYPESTORE.serialize_cdr(msg, ARRAY_TYPE)


def _write(path, storage=StoragePlugin.MCAP, odd=True):
    """A bag of the graph's topics and (``odd``) some a bulk reader must leave to rosbags, over many chunks."""
    rng = np.random.default_rng(7)
    types = TYPESTORE.types
    log = types["rcl_interfaces/msg/Log"]
    stamp = types["builtin_interfaces/msg/Time"]
    with Writer(path, version=9, storage_plugin=storage) as writer:
        cons = {name: writer.add_connection(name, msgtype, typestore=TYPESTORE) for name, msgtype in (
            ("/inverter/measurement", ARRAY_TYPE), ("/inverter/current_reference", ARRAY_TYPE),
            ("/labels_change", ARRAY_TYPE), ("/sizes_change", ARRAY_TYPE), ("/empty", ARRAY_TYPE),
            ("/rosout", "rcl_interfaces/msg/Log"), ("/clock", "rosgraph_msgs/msg/Clock"))
            if odd or "change" not in name}
        for k in range(N):
            values = rng.normal(scale=300.0, size=len(Measurement._fields))
            values[0], values[2] = k, SPECIAL[k % SPECIAL.size]
            t_ns = 50_000 * k
            # the graph's own bytes (rclpy's serialisation, padding zeroed) and rosbags' for the same layout
            writer.write(cons["/inverter/measurement"], t_ns, wire.MEASUREMENT.serialize(Measurement(*values)))
            writer.write(cons["/inverter/current_reference"], t_ns, _array("step,t,i_ref,theta,v_rms,freq",
                                                                          np.r_[k + 1, rng.normal(size=5)]))
            if odd:
                writer.write(cons["/labels_change"], t_ns, _array("step,a" if k < N // 2 else "step,b", np.r_[k, 1.0]))
                writer.write(cons["/sizes_change"], t_ns, _array("step,t", np.r_[k, 0.5][: 1 + k % 2]))
            if k % 100 == 0:
                writer.write(cons["/clock"], t_ns, TYPESTORE.serialize_cdr(types["rosgraph_msgs/msg/Clock"](
                    clock=stamp(sec=0, nanosec=t_ns)), "rosgraph_msgs/msg/Clock"))
                writer.write(cons["/rosout"], t_ns, TYPESTORE.serialize_cdr(log(
                    stamp=stamp(sec=0, nanosec=t_ns), level=20, name="inverter_plant", msg=f"trip {k}", file="f",
                    function="g", line=k), "rcl_interfaces/msg/Log"))
            if storage is StoragePlugin.MCAP and k % 37 == 36:
                writer.storage.close_chunk()  # type: ignore[union-attr]  # as the recorder seals at its gates
    return path


def _reference(bag):
    """Every topic as rosbags reads it: bag times and messages."""
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        out = {c.topic: ([], []) for c in reader.connections}
        for con, t_ns, raw in reader.messages():
            out[con.topic][0].append(t_ns)
            out[con.topic][1].append(reader.deserialize(raw, con.msgtype))
    return out


@pytest.mark.parametrize("label_length", range(1, 10))
def test_layout_matches_rclpy_serialisation(label_length):
    """Every alignment of the label's end: the size, the values' place and the signature are rclpy's."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    label = "abcdefghij"[:label_length]
    for n_values in range(4):
        msg = Float64MultiArray(data=[float(i) + 0.5 for i in range(n_values)])
        msg.layout.dim = [MultiArrayDimension(label=label, size=n_values, stride=n_values)]
        cdr = serialize_message(msg)
        layout = array_layout(label, n_values)
        assert len(cdr) == layout.size
        assert np.frombuffer(cdr, "<f8", offset=layout.values_at).tolist() == msg.data.tolist()
        assert all(cdr[at:at + len(part)] == part for at, part in layout.signature)


def test_bulk_read_equals_rosbags_bit_for_bit(tmp_path):
    bag = _write(tmp_path / "bag")
    reference = _reference(bag)
    assert list(read_topics(bag, lambda recorded: {"/clock"})) == ["/clock"]
    topics = read_topics(bag, lambda recorded: set(recorded))
    assert set(topics) == set(reference)
    in_place = {name for name, topic in topics.items() if topic.values is not None}
    assert in_place == {"/inverter/measurement", "/inverter/current_reference"}
    for name, topic in topics.items():
        stamps, messages = reference[name]
        assert topic.log_time_ns.tolist() == stamps, name
        if topic.values is not None:
            assert {m.layout.dim[0].label for m in messages} == {topic.label}
            expected = np.vstack([m.data for m in messages])
            assert topic.values.dtype == np.float64 and topic.values.tobytes() == expected.tobytes(), name
        else:
            assert topic.messages is not None and len(topic.messages) == len(messages)
            for ours, theirs in zip(topic.messages, messages, strict=True):
                msgtype = topic.msgtype
                assert TYPESTORE.serialize_cdr(ours, msgtype) == TYPESTORE.serialize_cdr(theirs, msgtype), name
    assert topics["/inverter/measurement"].values[:, 2].tobytes() == np.resize(SPECIAL, N).tobytes()


def test_tables_of_both_storages_are_equal(tmp_path):
    """``read_run`` of tables reads sqlite3 with rosbags and MCAP in bulk; the frames are the same."""
    mcap = read_tables(_write(tmp_path / "mcap", odd=False))
    sqlite = read_tables(_write(tmp_path / "sqlite", StoragePlugin.SQLITE3, odd=False))
    assert list(mcap) == list(sqlite) == ["/clock", "/inverter/current_reference", "/inverter/measurement", "/rosout"]
    for name, frame in mcap.items():
        assert frame.equals(sqlite[name]) and frame.dtypes.equals(sqlite[name].dtypes), name
    measurement = mcap["/inverter/measurement"]
    assert measurement["step"].tolist() == list(range(N))
    assert measurement["i_inv"].to_numpy().tobytes() == np.resize(SPECIAL, N).tobytes()
    assert mcap["/rosout"]["msg"].tolist() == [f"trip {k}" for k in range(0, N, 100)]
