"""The scenario runner end to end through real node processes: counts, event timing, determinism, a dying node."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from gfvsi_bringup.graph_client import NOTICE_AFTER_S
from gfvsi_bringup.nodes import NODES, NodeSpec
from gfvsi_bringup.processes import Graph, shm_files_in_use, shm_owned_by, shm_stem
from gfvsi_bringup.runner import run_scenario
from gfvsi_interfaces import schema as io
from gfvsi_tools.analysis.pipeline import analyse_bag
from gfvsi_tools.analysis.report import build_report
from hinf_controller.preset import NODE as HINF_NODE
from inverter_plant import load_parameters

pytestmark = pytest.mark.graph
TS = load_parameters().ts


def _command(spec: NodeSpec) -> str:
    """How the node's process shows in /proc/<pid>/cmdline (NUL-separated): its module and own arguments."""
    return "\0".join((spec.module, *spec.arguments))


HINF_COMMAND = _command(NODES[HINF_NODE])
SHORT = """duration_s: 0.05
controller: hinf
warmup_s: 0.01
initial:
  inverter_plant: {l_th: 1.0e-4}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.02, node: inverter_plant, parameter: l_th, value: 5.3e-4}
  - {t_s: 0.03, node: pll_refgen, parameter: p_ref, value: 5000.0}
"""


RECORDS = {io.MEASUREMENT_TOPIC: io.Measurement, io.REFERENCE_TOPIC: io.Reference, io.COMMAND_TOPIC: io.Command}


def read_topics(bag: Path, namespace: str = "") -> dict[str, list[tuple[float, ...]]]:
    """Decoded per-step topics of a bag (the graph in ``namespace``), as records in bag order."""
    names = {f"{namespace}/{topic}": topic for topic in RECORDS}
    topics: dict[str, list[tuple[float, ...]]] = {topic: [] for topic in RECORDS}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in names]
        for connection, _, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            topic = names[connection.topic]
            record = RECORDS[topic]
            assert message.layout.dim[0].label.split(",") == list(record._fields)
            topics[topic].append(record._make(message.data))
    return topics


def column(records: list[tuple[float, ...]], field: str) -> np.ndarray:
    """One field of decoded records."""
    return np.array([getattr(record, field) for record in records])


def test_short_scenario_lands_every_event_on_its_step_and_repeats_bit_for_bit(tmp_path: Path) -> None:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(SHORT)
    n_steps = round(0.06 / TS)  # 10 ms warm-up + 50 ms
    runs = []
    for name in ("first", "second"):
        result = run_scenario(scenario, tmp_path / name, show=lambda _line: None, udp_only=True)
        assert result.steps == n_steps
        topics = read_topics(result.bag)
        measurements = topics[io.MEASUREMENT_TOPIC]
        # Exactly one measurement, one reference and one command per step, in order.
        assert column(measurements, "step").tolist() == list(range(n_steps))
        assert column(topics[io.REFERENCE_TOPIC], "step").tolist() == list(range(1, n_steps + 1))
        assert column(topics[io.COMMAND_TOPIC], "step").tolist() == list(range(n_steps))
        # Sample k is at t = k ts - warmup; the plant's l_th field changes exactly at the event's step
        # (t = 0.02 s: step 600).
        t = column(measurements, "t")
        assert t[0] == pytest.approx(-0.01, abs=1e-12) and t[600] == pytest.approx(0.02, abs=1e-12)
        l_th = column(measurements, "l_th")
        assert np.flatnonzero(np.diff(l_th)).tolist() == [599]
        assert l_th[599] == 1.0e-4 and l_th[600] == 5.3e-4
        # The p_ref change at 0.03 s (step 800) first shows in the reference of step 801 (made from sample 800):
        # each reference is the paper's i_ref of its own theta and v_rms fields with the set-point then in force.
        references = topics[io.REFERENCE_TOPIC]
        step, i_ref, theta, v_rms = (column(references, f) for f in ("step", "i_ref", "theta", "v_rms"))
        locked = step >= 300  # v_rms above the reference generator's 0.5 pu floor from here on
        step, i_ref, theta, v_rms = step[locked], i_ref[locked], theta[locked], v_rms[locked]
        assert v_rms.min() > 0.5 * 240.0
        p_ref = np.where(step <= 800, 10450.0, 5000.0)
        expected = np.sqrt(2.0) * np.hypot(p_ref, 3434.75) / v_rms * np.sin(theta - np.arctan2(3434.75, p_ref))
        assert np.max(np.abs(i_ref - expected)) < 1e-9
        assert (result.out / "scenario.yaml").is_file()
        # parameters.yaml is a params file rclpy reads, each node under its full name with its values at the start.
        file = str(result.out / "parameters.yaml")
        started = {node: {key: Parameter.from_parameter_msg(message).value
                          for key, message in parameter_dict_from_yaml_file(file, target_nodes=[node]).items()}
                   for node in ("/inverter_plant", "/pll_refgen", "/hinf_controller")}
        assert started["/inverter_plant"]["l_th"] == 1.0e-4 and started["/inverter_plant"]["time_origin"] == 0.01
        assert started["/inverter_plant"]["run_until_step"] == 0  # held at the first gate
        assert (started["/pll_refgen"]["p_ref"], started["/pll_refgen"]["q_ref"]) == (10450.0, 3434.75)
        assert started["/hinf_controller"]["preset"] == "hinf" and started["/hinf_controller"]["active"] is True
        runs.append(topics)
    for topic in runs[0]:
        assert runs[0][topic] == runs[1][topic], f"{topic} differs between two runs of the same scenario"

    # The analysis builds its report on this real bag: the warm-up, the start, the two events; PNG figures.
    files = build_report([analyse_bag(tmp_path / "first")], tmp_path / "analysis")
    summary = json.loads(files.summary_json.read_text())
    assert [s["t_start"] for s in summary["runs"][0]["segments"]] == pytest.approx([-0.01, 0.0, 0.02, 0.03])
    assert files.figures and all(f.read_bytes().startswith(b"\x89PNG\r\n\x1a\n") for f in files.figures)


def _children(pid: int) -> list[int]:
    text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    return [int(child) for child in text.split()]


LONG_STEPS = 40_000  # the long run's 2 s


def _runner(tmp_path: Path, shared_memory: bool = False, composed: bool = False) -> tuple[subprocess.Popen[str], Path]:
    """``run_scenario`` (the executable's module) of a 2 s scenario as a process, just started.

    UDP only unless ``shared_memory``: a killed process would leave Fast DDS shared-memory files behind.
    """
    scenario = tmp_path / "long.yaml"
    scenario.write_text(SHORT.replace("duration_s: 0.05", "duration_s: 2.0").replace("warmup_s: 0.01", "warmup_s: 0.0"))
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    if not shared_memory:
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    runner = subprocess.Popen(
        [sys.executable, "-m", "gfvsi_bringup.run_cli", str(scenario), "--out", str(out),
         *(["--composed"] if composed else [])],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )
    return runner, out


def _start_long_run(tmp_path: Path, shared_memory: bool = False, composed: bool = False
                    ) -> tuple[subprocess.Popen[str], Path]:
    """:func:`_runner`, returned once simulated time runs."""
    runner, out = _runner(tmp_path, shared_memory, composed)
    assert runner.stdout is not None
    for line in runner.stdout:
        if "step " in line and f"/ {LONG_STEPS}" in line:
            break
    return runner, out


def _timed(command: list[str]) -> float:
    """Wall-clock seconds a command takes to exit 0."""
    started = time.monotonic()
    subprocess.run(command, check=True, capture_output=True)
    return time.monotonic() - started


def _unused_since(before: set[str]) -> set[str]:
    """The /dev/shm files that came since ``before`` and that no live process uses.

    A Fast DDS port's mutex (``sem.<port>_mutex``) is mapped only while the port is written to: it is in use while
    its port is.
    """
    in_use = shm_files_in_use()
    return {name for name in set(os.listdir("/dev/shm")) - before - in_use
            if not (name.startswith("sem.") and name[len("sem."):].removesuffix("_mutex") in in_use)}


def _assert_quiet_shutdown(out: Path) -> None:
    """A node ended by a signal logs no traceback: the end was asked for."""
    noisy = [log.name for log in (out / "logs").glob("*.log") if "Traceback" in log.read_text(errors="replace")]
    assert not noisy, f"tracebacks in {noisy}"


def _recorded_steps(out: Path) -> list[int]:
    steps = [int(m.step) for m in read_topics(out / "bag")[io.MEASUREMENT_TOPIC]]
    assert steps and steps == list(range(len(steps)))  # what was recorded up to then, in order, readable
    return steps


def test_a_killed_controller_stops_the_run_names_the_node_and_leaves_a_readable_bag(tmp_path: Path) -> None:
    runner, out = _start_long_run(tmp_path)
    try:
        controller = next(
            pid for pid in _children(runner.pid) if HINF_COMMAND in Path(f"/proc/{pid}/cmdline").read_text()
        )
        killed_at = time.monotonic()
        os.kill(controller, signal.SIGKILL)
        _, stderr = runner.communicate(timeout=30)
        assert time.monotonic() - killed_at < 10.0
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait()
    assert runner.returncode == 1
    assert "node 'hinf_controller' died" in stderr
    _recorded_steps(out)


def test_a_run_on_shared_memory_leaves_dev_shm_as_it_found_it_even_when_a_node_is_killed(tmp_path: Path) -> None:
    before = set(os.listdir("/dev/shm"))
    # Another graph beside it on shared memory (its own domain), started after the look at /dev/shm: its files
    # are new, and some (its ports' mutexes) no process maps while it runs, so only their owners tell them apart.
    with Graph(tmp_path / "beside") as beside:
        beside.start("plant", "inverter_plant.plant_node", {"run_until_step": 0, "min_readers": 1})
        beside.start("controller", "gfvsi_testing.proportional_controller", {})
        runner, out = _start_long_run(tmp_path, shared_memory=True)
        try:
            ours = shm_owned_by([runner.pid, *_children(runner.pid)])  # the runner's client and its nodes
            controller = next(
                pid for pid in _children(runner.pid) if HINF_COMMAND in Path(f"/proc/{pid}/cmdline").read_text()
            )
            killed = shm_owned_by([controller])
            os.kill(controller, signal.SIGKILL)  # its segments stay: nobody is left to remove them
            _, stderr = runner.communicate(timeout=30)
        finally:
            if runner.poll() is None:
                runner.kill()
                runner.wait()
        assert runner.returncode == 1 and "node 'hinf_controller' died" in stderr
        theirs = shm_owned_by([node.process.pid for node in beside.processes])
        assert killed and killed <= ours and theirs and not ours & theirs
        # A port's number is taken again by the next participant that opens one (a neighbour's, once this graph's
        # went): a file of one of this graph's names that a live process owns again is not left over.
        owned_now = shm_owned_by([int(process.name) for process in Path("/proc").glob("[0-9]*")])
        assert {name for name in os.listdir("/dev/shm") if shm_stem(name) in ours - owned_now} == set()
        # What a look at all of /dev/shm would have blamed on this run: the other graph's files.
        unused = set(os.listdir("/dev/shm")) - before - shm_files_in_use()
        assert any(shm_stem(name) in theirs for name in unused)
        assert all(beside.processes[i].alive() for i in (0, 1))
    _recorded_steps(out)


def test_a_killed_recorder_stops_the_run_and_its_bag_is_recovered_with_a_count(tmp_path: Path) -> None:
    runner, out = _start_long_run(tmp_path)
    try:
        recorder = next(
            pid for pid in _children(runner.pid) if "gfvsi_bringup.recorder" in Path(f"/proc/{pid}/cmdline").read_text()
        )
        os.kill(recorder, signal.SIGKILL)
        _, stderr = runner.communicate(timeout=30)
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait()
    assert runner.returncode == 1
    assert "node 'bag_recorder' died" in stderr and "recover_bag rebuilt" in stderr
    found = re.search(rf"it holds (\d+) of the {LONG_STEPS} steps of the run \(the recorder had reported (\d+)\)",
                      stderr)
    held, reported = (int(n) for n in found.groups())
    assert _recorded_steps(out) == list(range(held))
    # What the recorder had reported it had, it had received; a kill loses at most its open chunk (< 0.25 s).
    assert held > 0 and reported - held <= round(0.25 / TS)
    assert (out / "bag.damaged").is_dir()


@pytest.mark.parametrize(("sig", "said"), [(signal.SIGINT, "Ctrl-C"), (signal.SIGTERM, "SIGTERM")])
def test_ctrl_c_or_sigterm_ends_every_node_and_leaves_a_readable_bag(tmp_path: Path, sig: int, said: str) -> None:
    runner, out = _start_long_run(tmp_path)
    try:
        children = _children(runner.pid)
        runner.send_signal(sig)
        _, stderr = runner.communicate(timeout=30)
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait()
    assert runner.returncode == 1 and f"interrupted ({said})" in stderr
    assert len(children) == 4 and not any(Path(f"/proc/{pid}").exists() for pid in children)
    _recorded_steps(out)
    _assert_quiet_shutdown(out)


def test_a_stalled_plant_is_reported_while_the_runner_waits(tmp_path: Path) -> None:
    runner, out = _start_long_run(tmp_path)
    plant = next(pid for pid in _children(runner.pid) if "plant_node" in Path(f"/proc/{pid}/cmdline").read_text())
    try:
        os.kill(plant, signal.SIGSTOP)
        stopped = time.monotonic()
        assert runner.stdout is not None
        line = next((line for line in runner.stdout if "still waiting" in line), "")
        # Said after NOTICE_AFTER_S (5 s), naming what is awaited (the plant's step or its parameter service,
        # whichever the runner was at), while the runner keeps waiting.
        assert "inverter_plant to answer" in line or "the plant to reach step" in line, runner.communicate(timeout=30)
        assert time.monotonic() - stopped < NOTICE_AFTER_S + 10.0
        assert runner.poll() is None
    finally:
        if Path(f"/proc/{plant}").exists():
            os.kill(plant, signal.SIGCONT)
        runner.send_signal(signal.SIGINT)
        runner.communicate(timeout=30)
        if runner.poll() is None:
            runner.kill()
            runner.wait()
    _recorded_steps(out)


# One gate per node to stop there (events at 4 steps), each for longer than the plant's watchdog time-out (2 s) and
# the runner's stall notice (5 s), shorter than a DDS participant's lease (20 s).
STALL_S = 8.0
STALLED = """duration_s: 0.03
controller: hinf
warmup_s: 0.005
initial:
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.005, node: inverter_plant, parameter: l_th, value: 5.3e-4}
  - {t_s: 0.01, node: pll_refgen, parameter: p_ref, value: 5000.0}
  - {t_s: 0.015, node: inverter_plant, parameter: grid_voltage_scale, value: 0.8}
  - {t_s: 0.02, node: pll_refgen, parameter: q_ref, value: 0.0}
"""
# What the bag must hold alike: the data. /rosout lines carry wall-clock stamps, sim_status the wall-clock
# steps_per_s and, first, whichever latched status the recorder matched in time for.
SAME = (io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC, io.CLOCK_TOPIC, io.TRIP_TOPIC)


def _bag_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Every message of the :data:`SAME` topics as (bag time ns, CDR bytes), in bag order."""
    names = {f"/{topic}": topic for topic in SAME}
    messages: dict[str, list[tuple[int, bytes]]] = {topic: [] for topic in SAME}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in names]
        for connection, stamp, raw in reader.messages(connections=connections):
            messages[names[connection.topic]].append((stamp, bytes(raw)))
    return messages


def test_a_node_stopped_for_8_s_makes_the_run_slower_and_changes_nothing(tmp_path: Path) -> None:
    scenario = tmp_path / "stalled.yaml"
    scenario.write_text(STALLED)
    undisturbed = run_scenario(scenario, tmp_path / "undisturbed", show=lambda _line: None)
    stopped = [io.PLANT_NODE, io.REFGEN_NODE, HINF_NODE, io.RECORDER_NODE]  # one per event gate, in order
    continued: list[threading.Timer] = []
    lines: list[str] = []

    def stop_one(_step: int) -> None:
        # At a gate, just before the release: the plant then waits on the stopped node (or, the plant stopped,
        # the runner's release waits on it).
        command = _command(NODES[stopped[len(continued)]])
        pid = next(pid for pid in _children(os.getpid()) if command in Path(f"/proc/{pid}/cmdline").read_text())
        os.kill(pid, signal.SIGSTOP)
        timer = threading.Timer(STALL_S, os.kill, (pid, signal.SIGCONT))
        continued.append(timer)
        timer.start()

    start = time.monotonic()
    try:
        stalled = run_scenario(scenario, tmp_path / "stalled", show=lines.append,
                               on_gate=lambda step: stop_one(step) if len(continued) < len(stopped) else None)
    finally:
        for timer in continued:
            timer.join()  # SIGCONT also when the run failed: no stopped process is left behind
    wall = time.monotonic() - start
    assert len(continued) == len(stopped)
    assert wall > len(stopped) * STALL_S  # every stall held the run up
    assert not any("tripped" in line for line in lines)
    assert stalled.steps == undisturbed.steps == round(0.035 / TS)
    expected, got = _bag_messages(undisturbed.bag), _bag_messages(stalled.bag)
    for topic in SAME:
        assert got[topic] == expected[topic], f"{topic} differs after the stalls"
    assert len(got[io.MEASUREMENT_TOPIC]) == stalled.steps and got[io.TRIP_TOPIC] == []
    # The plant saw its controller late beyond the watchdog and waited: slow, not dead.
    assert "still matched (slow, not dead)" in (tmp_path / "stalled" / "logs" / "inverter_plant.log").read_text()


def test_a_killed_runner_takes_its_nodes_along_and_the_bag_is_closed(tmp_path: Path) -> None:
    runner, out = _start_long_run(tmp_path)
    children = _children(runner.pid)
    runner.kill()  # SIGKILL: no clean-up in the runner; the children get SIGTERM from the kernel (PDEATHSIG)
    runner.wait()
    deadline = time.monotonic() + 20.0
    while any(Path(f"/proc/{pid}").exists() for pid in children) and time.monotonic() < deadline:
        time.sleep(0.05)  # polling for process exit: there is nothing to wait on for non-children
    leftover = [pid for pid in children if Path(f"/proc/{pid}").exists()]
    for pid in leftover:
        os.kill(pid, signal.SIGKILL)
    assert not leftover, "nodes outlived their runner"
    assert (out / "bag" / "metadata.yaml").is_file()  # the recorder closed the bag on SIGTERM
    _recorded_steps(out)
    _assert_quiet_shutdown(out)


def test_integers_where_the_nodes_take_doubles_run_through_the_graph(tmp_path: Path) -> None:
    # Both were accepted by the checker and then refused by a node: l_th: 0 killed the plant at start-up, an
    # integer p_ref stopped the run at its event ("expected Type.DOUBLE got Type.INTEGER").
    scenario = tmp_path / "ints.yaml"
    scenario.write_text("duration_s: 0.02\ncontroller: pr\ninitial:\n  inverter_plant: {l_th: 0}\n"
                        "  pll_refgen: {p_ref: 10450, q_ref: 0}\nevents:\n"
                        "  - {t_s: 0.01, node: pll_refgen, parameter: p_ref, value: 5000}\n")
    result = run_scenario(scenario, tmp_path / "run", show=lambda _line: None, udp_only=True)
    assert result.steps == round(0.02 / TS)


@pytest.mark.parametrize(("delay_s", "composed"), [(0.2, False), (1.5, True)])
def test_a_second_run_on_one_out_is_refused_at_once_and_the_first_keeps_every_step(
    tmp_path: Path, delay_s: float, composed: bool
) -> None:
    # Before, the second passed the "bag exists" check before the first's recorder made bag/, failed, and its
    # automatic recovery moved the first run's live bag away: the first said 40 000 steps, its bag held 0 to 7 400.
    first, out = _runner(tmp_path, composed=composed)
    try:
        time.sleep(delay_s)
        # The bare start of a Python process that imports the claim, measured now: on a loaded machine it alone
        # may take most of a second, which is not the tool's doing.
        started = time.monotonic()
        subprocess.run([sys.executable, "-c", "import gfvsi_common.outdir"], check=True)
        bare = time.monotonic() - started
        started = time.monotonic()
        second = subprocess.run([sys.executable, "-m", "gfvsi_bringup.run_cli", str(tmp_path / "long.yaml"), "--out",
                                 str(out), *(["--composed"] if composed else [])],
                                capture_output=True, text=True, timeout=60, check=False)
        refused_in = time.monotonic() - started
        _, stderr = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert second.returncode == 2 and f"is in use by run_scenario (pid {first.pid}" in second.stderr, second.stderr
    assert refused_in <= bare + 1.0, (refused_in, bare)
    assert first.returncode == 0, stderr
    assert _recorded_steps(out) == list(range(LONG_STEPS))
    assert json.loads((out / "run.json").read_text())["steps"] == LONG_STEPS
    assert sorted(p.name for p in out.iterdir()) == [".gfvsi-lock", "bag", "logs", "parameters.yaml", "run.json",
                                                      "scenario.yaml", "system.yaml"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_signal_to_the_composed_process_ends_the_run_within_5_s_naming_it(tmp_path: Path, sig: int) -> None:
    # SIGTERM used to leave the runner waiting 600 s for a parameter service of a process that had ended.
    runner, out = _start_long_run(tmp_path, composed=True)
    try:
        [composed] = _children(runner.pid)
        signalled = time.monotonic()
        os.kill(composed, sig)
        _, stderr = runner.communicate(timeout=60)
        took = time.monotonic() - signalled
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait()
    assert runner.returncode == 1 and "node 'composed' died" in stderr, stderr
    # Within 5 s beyond rebuilding the bag (after a SIGKILL, whose open chunk is lost): the rebuild's time is the
    # machine's, not the runner's (2-3 s of rosbags' type store, QoS and writer on a loaded machine), so the test
    # times it again on a copy under the same load, in a fresh process less that process's bare start and imports.
    damaged = out / "bag.damaged"
    rebuild_s = 0.0
    if damaged.exists():
        shutil.copytree(damaged, tmp_path / "again" / "bag")
        bare_s = _timed([sys.executable, "-c", "import gfvsi_bringup.recover"])
        rebuild_s = _timed([sys.executable, "-m", "gfvsi_bringup.recover", str(tmp_path / "again" / "bag")]) - bare_s
    assert took < 5.0 + rebuild_s, (took, rebuild_s)
    # The steps come from the bag the recorder sealed (a SIGKILL loses its open chunk: the runner recovers it).
    found = re.search(rf"holds (\d+) of the {LONG_STEPS} steps of the run", stderr)
    assert found is not None, stderr
    assert _recorded_steps(out) == list(range(int(found.group(1))))
    assert ("recover_bag rebuilt" in stderr) == (sig == signal.SIGKILL)


def test_the_files_a_killed_runner_leaves_in_dev_shm_go_with_the_next_run(tmp_path: Path) -> None:
    before = set(os.listdir("/dev/shm"))
    runner, _ = _start_long_run(tmp_path, shared_memory=True)
    children = _children(runner.pid)
    runner.kill()  # its own participant's segment and ports cannot be removed by anyone but a later process
    runner.wait()
    deadline = time.monotonic() + 20.0
    while any(Path(f"/proc/{pid}").exists() for pid in children) and time.monotonic() < deadline:
        time.sleep(0.05)  # polling for process exit: there is nothing to wait on for non-children
    left = _unused_since(before)
    assert left, "a SIGKILLed runner left nothing in /dev/shm: the test reproduces nothing"
    lines: list[str] = []
    next_run = tmp_path / "next"
    (next_run / "in").mkdir(parents=True)
    (next_run / "in" / "short.yaml").write_text(SHORT)
    run_scenario(next_run / "in" / "short.yaml", next_run / "run", show=lines.append)
    # Said with a count; other graphs on the machine may clean some of the files first, so it may be fewer.
    said = next(line for line in lines if "Fast DDS shared-memory file(s) from /dev/shm" in line)
    assert int(re.search(r"removed (\d+) ", said).group(1)) >= 1
    # Only the killed runner's own files are judged: another graph on the machine may leave its own meanwhile.
    assert _unused_since(before) & left == set()
