"""``recover_bag`` on MCAP files cut short the way a SIGKILL leaves them: every complete chunk comes back, in order,
with its types and QoS; bad input is refused with a reason. (The real SIGKILL is in scripts/test/test_recorder.py.)"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from gfvsi_bringup.recorder import TOPICS, _bag_qos
from gfvsi_bringup.recover import RecoveryError, main, recover_bag
from gfvsi_interfaces.schema import reorder

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
N = 60_000  # ~6 MiB of messages: six chunks of rosbags' 1 MiB
T0 = 1_000_000  # ns, log time of message 0


def _write(bag: Path) -> None:
    array = TYPESTORE.types["std_msgs/msg/Float64MultiArray"]
    layout = TYPESTORE.types["std_msgs/msg/MultiArrayLayout"]
    dim = TYPESTORE.types["std_msgs/msg/MultiArrayDimension"]
    measurement = TOPICS[0]
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection("/inverter/measurement", measurement.type_name, typestore=TYPESTORE,
                                           offered_qos_profiles=[_bag_qos(measurement.qos)])
        for k in range(N):
            message = array(layout([dim("step,t,x", 3, 3)], 0), np.array([k, k * 5e-5, np.sin(k)], dtype=np.float64))
            writer.write(connection, T0 + k, TYPESTORE.serialize_cdr(message, measurement.type_name))


def _steps(bag: Path) -> list[int]:
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        [connection] = reader.connections
        assert connection.ext.offered_qos_profiles[0].history.name == "KEEP_ALL"
        messages = (reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages())
        return [int(reorder(m.layout.dim[0].label, m.data, ("step", "t", "x"))[0]) for m in messages]


@pytest.mark.parametrize("kept", [0.3, 0.6, 0.95])
def test_a_cut_file_gives_back_every_complete_chunk_in_order(tmp_path: Path, kept: float) -> None:
    bag = tmp_path / "bag"
    _write(bag)
    mcap = bag / "bag.mcap"
    data = mcap.read_bytes()
    cut = int(kept * len(data))
    with mcap.open("rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    # Exactly the messages of the chunks that end before the cut come back; message k is logged at T0 + k ns.
    complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
    expected = complete[-1].message_end_time - T0 + 1 if complete else 0
    mcap.write_bytes(data[:cut])
    (bag / "metadata.yaml").unlink()
    result = recover_bag(bag)
    steps = _steps(bag)
    assert len(chunks) >= 3 and expected > 0 and steps == list(range(expected))
    assert result.counts["/inverter/measurement"] == expected and result.damaged.is_dir()


def test_a_readable_bag_is_left_as_it_is(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag)
    before = (bag / "bag.mcap").read_bytes()
    result = recover_bag(bag)
    assert result.damaged is None and result.counts["/inverter/measurement"] == N
    assert (bag / "bag.mcap").read_bytes() == before


def test_bad_input_is_refused_with_the_reason(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([str(tmp_path / "missing")]) == 2
    assert "not a bag directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(RecoveryError, match=r"expected one \.mcap file, found 0"):
        recover_bag(tmp_path / "empty")
    (tmp_path / "header_only").mkdir()
    (tmp_path / "header_only" / "header_only.mcap").write_bytes(b"\x89MCAP0\r\n")
    with pytest.raises(RecoveryError, match="no complete chunk"):
        recover_bag(tmp_path / "header_only")


def test_a_recovery_touches_no_folder_it_did_not_create(tmp_path: Path) -> None:
    # An earlier tool's '.bag.recovering' beside the bag was removed by the recovery (rmtree) before.
    bag = tmp_path / "bag"
    _write(bag)
    data = (bag / "bag.mcap").read_bytes()
    (bag / "bag.mcap").write_bytes(data[: len(data) // 2])
    (bag / "metadata.yaml").unlink()
    foreign = tmp_path / ".bag.recovering"
    foreign.mkdir()
    (foreign / "keep.txt").write_text("someone else's")
    result = recover_bag(bag)
    assert result.damaged.is_dir() and (foreign / "keep.txt").read_text() == "someone else's"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".bag.recovering", "bag", "bag.damaged"]


def test_a_bag_a_live_process_writes_is_refused_and_left_in_place(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag)
    (bag / "metadata.yaml").unlink()  # unfinished, as a recorder's bag is while it records
    holder = subprocess.Popen(
        [sys.executable, "-c", f"f = open({str(bag / 'bag.mcap')!r}, 'ab'); print('open', flush=True); input()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "open\n"
        with pytest.raises(RecoveryError, match=rf"is open in process {holder.pid}"):
            recover_bag(bag)
    finally:
        holder.kill()
        holder.wait()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
