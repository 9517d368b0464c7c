"""``run_scenario``: run a scenario file through the real node graph and record it to a rosbag2 bag.

Starts the plant, pll_refgen, the controller(s) and the recorder as separate processes on a fresh ROS domain (or in
a namespace of a domain shared with other runs), waits until every topic is matched, then gates simulated time: the
plant runs to the step of the next event and holds; once the recorder holds every message of the steps before it,
the runner sets the event's parameters through the nodes' SetParameters services and releases the plant. The data
recorded therefore depend only on the scenario, never on timing, and a rejected value stops the run with the node's
reason. Every process is ended on completion, on Ctrl-C and when any of them dies (every wait of the runner checks
them); if the recorder died, its bag is rebuilt from the complete chunks (``recover_bag``), and a failed run says how
many steps its bag holds. The run directory is the run's alone (:func:`gfvsi_common.outdir.claim_output_dir`: a
second run on it is refused at once, a folder with files is refused without ``--force``, a bag never overwritten),
and ``run.json`` is written from what the closed bag holds. When the grid leaves the box the controller in charge was
designed for, the runner warns once as the run gets there.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import functools
import json
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from std_msgs.msg import Float64MultiArray

from gfvsi_common import registry
from gfvsi_common.config import ParameterError
from gfvsi_common.outdir import OutputDir, OutputDirError, claim_output_dir
from gfvsi_interfaces import schema as io
from gfvsi_interfaces import wire
from hinf_controller.c_backend import BACKENDS
from inverter_plant import load_parameters
from inverter_plant.parameters import default_parameters_path

from .design_range import RangeWarning, controller_file, range_warnings
from .graph_client import GraphClient, GraphError
from .nodes import CONTROLLER_NODES, NODES
from .processes import DomainError, DomainLease, Graph, NodeProcess, check_namespace, clean_stale_shared_memory
from .recover import RecoveryError, recover_bag, sealed_counts
from .scenario import Scenario, ScenarioError, resolve_scenario
from .scenario_file import event_step, load_scenario_file, total_steps

PLANT, REFGEN, RECORDER = io.PLANT_NODE, io.REFGEN_NODE, io.RECORDER_NODE
BACKEND = "backend"  # the node option of the presets that can run as their C export (hinf_controller.preset)
PROGRESS_STEPS = 20_000  # gate at least this often to report progress (1 s of simulated time)
GATE_TIMEOUT_S = 600.0  # wall clock s a node may take to answer at a gate, the plant to reach the next gate


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C: every node is ended and the bag closed."""


def _terminate(_signum: int, _frame: object) -> None:
    raise Terminated


class RunError(RuntimeError):
    """The run could not complete; the message says which node or request failed and why."""


class OutputError(ValueError):
    """The run directory cannot be used (another run holds it, it holds files or a bag, or cannot be written)."""


#: what a run writes into its directory (beside ``bag/``)
RUN_FILES = ("scenario.yaml", "system.yaml", "parameters.yaml", "run.json", "logs")


@dataclass
class RunResult:
    """Where a completed run is and what it did; times in s of wall clock.

    ``sim_wall_s`` is the simulation proper (from the release at step 0 to the last step recorded), ``wall_s`` the
    whole run (validation, start-up and discovery, simulation, shutdown).
    """

    out: Path
    bag: Path
    steps: int
    sim_wall_s: float
    counts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    startup_s: float = 0.0

    @property
    def steps_per_s(self) -> float:
        """Control steps simulated per second of wall-clock time (``steps / sim_wall_s``)."""
        return self.steps / self.sim_wall_s


def _plan(scenario: Scenario, ts: float) -> list[tuple[int, dict[str, dict[str, Any]]]]:
    """Gate steps with the parameter changes to make there, grouped per node (set together, in file order)."""
    n_steps = total_steps(scenario, ts)
    changes: dict[int, dict[str, dict[str, Any]]] = {}
    for event in scenario.events:
        step = event_step(event.t + scenario.warmup, ts)
        changes.setdefault(step, {}).setdefault(event.node, {})[event.parameter] = event.value
    gates = sorted({*changes, *range(PROGRESS_STEPS, n_steps, PROGRESS_STEPS), n_steps} - {0})
    return [(step, changes.get(step, {})) for step in gates]


def _recorded_up_to(counts: dict[str, int], step: int) -> bool:
    """Whether the recorder's ``counts`` hold every per-step message up to ``step``."""
    return all(counts.get(name, -1) >= step for name in ("measurement", "reference", "command"))


class _Progress:
    def __init__(self, n_steps: int, ts: float, warmup: float, show: Callable[[str], None]) -> None:
        self.n_steps, self.ts, self.warmup, self.show = n_steps, ts, warmup, show
        self.start = time.monotonic()

    def __call__(self, step: int) -> None:
        elapsed = max(time.monotonic() - self.start, 1e-9)
        rate = step / elapsed
        self.show(
            f"  t = {step * self.ts - self.warmup:6.3f} / {self.n_steps * self.ts - self.warmup:.3f} s   "
            f"step {step:>6} / {self.n_steps}"
            f"   {rate:7,.0f} steps/s   real-time factor {rate * self.ts:.3f}"
        )


def run_scenario(
    scenario_file: str | Path,
    out: str | Path,
    controller: str | None = None,
    bridge: str = "averaged",
    show: Callable[[str], None] = print,
    udp_only: bool = False,
    namespace: str = "",
    domain: DomainLease | None = None,
    composed: bool = False,
    on_gate: Callable[[int], None] | None = None,
    force: bool = False,
    claim: OutputDir | None = None,
    system: str | Path | None = None,
    backend: str = "python",
) -> RunResult:
    """Run one scenario; see the module docstring.

    Parameters
    ----------
    scenario_file : path
    out : path
        Run directory: ``bag/``, ``scenario.yaml``, ``system.yaml`` (the inverter's system file the nodes ran on,
        copied; the analysis reads its ratings), ``parameters.yaml`` (the nodes' parameters as they started, a
        standard params file), ``logs/``.
    controller : str, optional
        A registered preset (:mod:`gfvsi_common.registry`) that replaces the scenario's controller(s).
    bridge : {'averaged', 'switched'}
    show : callable
        Receives progress lines.
    udp_only : bool
        Fast DDS without shared memory (see :func:`gfvsi_bringup.processes.graph_environment`).
    namespace : str
        Run the whole graph in this namespace (e.g. ``/inv1``); every name the graph uses is relative.
    domain : DomainLease, optional
        Run in this domain, held by the caller, e.g. beside other runs in other namespaces
        (:func:`gfvsi_bringup.processes.claim_domain_id`); by default the run claims a free domain of its own.
    composed : bool
        Run every node in one process on one lockstep executor (:mod:`gfvsi_bringup.composed`) instead of one
        process per node; the topics, parameters, gates and the bag are the same.
    on_gate : callable, optional
        Receives the step of every gate the plant has reached (events, and at least every ``PROGRESS_STEPS``).
    force : bool
        Write into ``out`` although it holds files (the run's own files are overwritten, nothing else is touched);
        a ``bag/`` there is refused all the same.
    claim : OutputDir, optional
        ``out`` as the caller claimed it (:mod:`gfvsi_bringup.run_cli` does, before the imports); by default the run
        claims ``out`` itself.
    system : path, optional
        The inverter's system file, in place of the scenario's ``system`` (default: that, else the shipped one).
    backend : {'python', 'c'}
        What computes the step of the presets with a ``backend`` option (the H-infinity node's): the Python runtime,
        or the design's C export in float32 (:mod:`hinf_controller.c_backend`); a run without such a preset refuses
        'c'.

    Raises
    ------
    ScenarioError
        The file is invalid (nothing was started).
    OutputError
        ``out`` is another live run's, holds a bag, holds files (without ``force``) or cannot be written.
    RunError
        A node died, rejected a value or did not answer; everything started has been ended.
    """
    started = time.monotonic()
    scenario = load_scenario_file(scenario_file, controller, system=system)
    params = load_parameters(scenario.system)
    if bridge not in ("averaged", "switched"):
        raise ScenarioError(f"--bridge must be 'averaged' or 'switched', got {bridge!r}")
    if backend not in BACKENDS:
        raise ScenarioError(f"--backend must be one of {list(BACKENDS)}, got {backend!r}")
    try:
        check_namespace(namespace)
    except ValueError as error:
        raise ScenarioError(f"--namespace: {error}") from None
    assert scenario.controller is not None and scenario.duration is not None
    controller_nodes = [CONTROLLER_NODES[preset] for preset in scenario.controllers]
    if backend != "python" and not any(map(_has_backend, scenario.controllers)):
        runs_c = [row.name for row in registry.rows() if _has_backend(row.name)]
        raise ScenarioError(f"--backend {backend} runs the presets that have a C export ({runs_c}), but this run has "
                            f"only {list(scenario.controllers)}")
    own = _claim(out, Path(scenario_file), force) if claim is None else None
    held = claim if claim is not None else own
    assert held is not None
    try:
        if claim is not None:
            _check_claimed(claim, Path(scenario_file))
        return _run(held, scenario_file, scenario, params, controller_nodes, bridge, show, udp_only,
                    namespace, domain, composed, on_gate, started, backend)
    finally:
        if own is not None:
            own.release()


def _has_backend(preset: str) -> bool:
    """Whether ``preset``'s node takes the ``backend`` option (runs the preset as its C export on request)."""
    return BACKEND in (option.name for option in registry.preset(preset).options)


def _claim(out: str | Path, scenario_file: Path, force: bool) -> OutputDir:
    """Claim the run directory: refused when another run holds it, it holds a bag, or files (without ``force``)."""
    if str(out) == "":
        raise OutputError("--out is empty; give a run directory")
    try:
        claim = claim_output_dir(out, "run_scenario", force=force, reuse=lambda existing: "bag" in existing)
    except OutputDirError as error:
        raise OutputError(str(error)) from None
    try:
        _check_claimed(claim, scenario_file)
    except OutputError:
        claim.release()
        raise
    return claim


def _check_claimed(claim: OutputDir, scenario_file: Path) -> None:
    """Refuse a claimed run directory that holds a bag, or the scenario file among the files the run writes."""
    bag = claim.path / "bag"
    if bag.exists() or bag.is_symlink():
        raise OutputError(f"{bag} exists already (bags are never overwritten); choose another --out")
    mine = {(claim.path / name).resolve() for name in RUN_FILES}
    source = scenario_file.resolve()
    if source in mine or any(parent in mine for parent in source.parents):
        raise OutputError(f"the scenario file {scenario_file} would be overwritten by the run; copy it elsewhere or "
                          "choose another --out")


def _run(claim: OutputDir, scenario_file: str | Path, scenario: Scenario, params: Any, controller_nodes: list[str],
         bridge: str, show: Callable[[str], None], udp_only: bool, namespace: str, domain: DomainLease | None,
         composed: bool, on_gate: Callable[[int], None] | None, started: float, backend: str) -> RunResult:
    """Run the validated scenario into the claimed directory (:func:`run_scenario`)."""
    run_dir = claim.path
    bag = run_dir / "bag"
    extra = len(controller_nodes) - 1  # every further controller reads measurement, reference and command too
    if not udp_only and (stale := clean_stale_shared_memory()):
        show(f"run_scenario: removed {len(stale)} Fast DDS shared-memory file(s) from /dev/shm that no live process "
             f"maps (left by a killed process): {', '.join(stale[:6])}{', ...' if len(stale) > 6 else ''}")
    n_steps = total_steps(scenario, params.ts)
    initial = {node: dict(values) for node, values in scenario.initial.items()}
    # Volatile per-step topics: each publisher starts only once all its readers have matched (its own
    # subscriptions count: a controller reads the command topic too).
    plant_start = {**initial.get(PLANT, {}), "bridge_model": bridge, "run_until_step": 0, "min_readers": 3 + extra,
                   "time_origin": scenario.warmup}
    on_c = " (C back-end)" if backend == "c" else ""
    show(f"run_scenario: {Path(scenario_file).name} with {' + '.join(scenario.controllers)}{on_c}, {bridge} bridge, "
         f"{scenario.warmup} s warm-up + {scenario.duration} s = {n_steps} steps -> {run_dir}")
    warnings = range_warnings(scenario)

    try:
        graph = Graph(run_dir / "logs", udp_only=udp_only, namespace=namespace, domain=domain).claim()
    except DomainError as error:
        raise RunError(str(error)) from error
    with graph:
        _write_scenario(run_dir / "scenario.yaml", scenario, Path(scenario_file))
        system_file = _copy_system(run_dir / "system.yaml", scenario.system)
        starts = {RECORDER: {"output": str(bag)}, PLANT: plant_start,
                  REFGEN: {**initial.get(REFGEN, {}), "min_readers": 2 + extra}}
        for i, (preset, node) in enumerate(zip(scenario.controllers, controller_nodes, strict=True)):
            # the preset's file for the scenario's system, found beside it, not beside the run's copy
            row = registry.preset(preset)
            starts[node] = {"active": i == 0, row.file_parameter: str(controller_file(scenario, preset)),
                            **initial.get(node, {}), "preset": preset, "min_readers": 3 + extra}
            if _has_backend(preset):
                starts[node][BACKEND] = backend
        for values in starts.values():
            values["system_file"] = system_file  # every node on the one inverter
        failure, recorder_process = None, None
        counts: dict[str, int] = {}
        try:
            # The runner's participant first: the nodes' first discovery announcements then find it (joining
            # after them, it waited up to 3.6 s for the next round, measured).
            with GraphClient(graph.domain_id, name="scenario_runner", namespace=namespace) as client:
                _watch_recorder(client, counts)
                recorder_process = _start_nodes(graph, starts, composed, run_dir, namespace)
                client.abort = graph.first_death  # every wait of the client ends as soon as a node dies
                result = _drive(client, graph, scenario, params.ts, controller_nodes, run_dir, show, warnings,
                                started, on_gate, counts)
        except GraphError as error:
            failure = str(error)
        except KeyboardInterrupt as interrupt:
            how = "SIGTERM" if isinstance(interrupt, Terminated) else "Ctrl-C"
            failure = f"interrupted ({how})"
        finally:
            graph.stop()
        if recorder_process is None:  # nothing was started
            raise RunError(failure or "the graph could not be started")
        code = recorder_process.process.returncode
        received = counts.get("measurement", 0)
        if code != 0:
            raise RunError(f"{failure or 'the recorder failed'}\n"
                           f"{_recover(bag, code, received, n_steps, namespace)}")
        if failure is not None:
            raise RunError(f"{failure}\n{_held(bag, received, n_steps, namespace)}")
    sealed = _sealed_steps(bag, n_steps, namespace)
    result = dataclasses.replace(result, wall_s=time.monotonic() - started, steps=sealed)
    _write_run_record(run_dir / "run.json", result, composed=composed, bridge=bridge, scenario=scenario,
                      ts=params.ts, backend=backend)
    return result


def _watch_recorder(client: GraphClient, counts: dict[str, int]) -> None:
    """Keep the recorder's latest counts (``recorder/status``) in ``counts``."""

    def on_status(message: Float64MultiArray) -> None:
        status = wire.RECORDER_STATUS.decode(message)
        counts.update({name: int(value) for name, value in status._asdict().items() if name not in ("step", "t")})

    client.node.create_subscription(Float64MultiArray, io.RECORDER_STATUS_TOPIC, on_status, wire.LATCHED_QOS)


def _step_topics(namespace: str) -> list[str]:
    ns = namespace.rstrip("/")
    return [f"{ns}/{topic}" for topic in (io.MEASUREMENT_TOPIC, io.REFERENCE_TOPIC, io.COMMAND_TOPIC)]


def _sealed_steps(bag: Path, n_steps: int, namespace: str) -> int:
    """Return the steps the closed bag holds (its MCAP summary), checked against ``metadata.yaml`` and ``n_steps``."""
    try:
        sealed, listed = sealed_counts(bag)
    except RecoveryError as error:
        raise RunError(f"the recorder ended, but its bag is not complete: {error}") from None
    topics = _step_topics(namespace)
    held = {topic: sealed.get(topic, 0) for topic in topics}
    if listed != sealed:
        raise RunError(f"{bag}/metadata.yaml lists {dict(listed)} messages but the bag holds {dict(sealed)}; the bag "
                       "was changed while it was recorded")
    if any(count != n_steps for count in held.values()):
        raise RunError(f"the bag holds {held} messages, expected exactly {n_steps} of each")
    return held[topics[0]]


def _held(bag: Path, received: int, n_steps: int, namespace: str) -> str:
    """Say how many steps the closed bag of a failed run holds, in one sentence."""
    try:
        sealed, _ = sealed_counts(bag)
    except RecoveryError as error:
        return f"the bag is not readable: {error}"
    steps = sealed.get(_step_topics(namespace)[0], 0)
    return f"the bag holds {steps} of the {n_steps} steps of the run (the recorder had reported {received})"


def _write_run_record(file: Path, result: RunResult, *, composed: bool, bridge: str, scenario: Scenario,
                      ts: float, backend: str) -> None:
    """Write ``run.json``: what ran, how long it took (s, wall clock) and the design-range warnings."""
    record = {
        "steps": result.steps, "wall_s": result.wall_s, "startup_s": result.startup_s,
        "sim_wall_s": result.sim_wall_s, "steps_per_s": result.steps_per_s,
        "realtime_factor": result.steps_per_s * ts, "composed": composed,
        "bridge": bridge, "controller": "+".join(scenario.controllers), "backend": backend,
        "warnings": result.warnings,
        "bag": str(result.bag),
    }
    file.write_text(json.dumps(record, indent=2) + "\n")


def _start_nodes(graph: Graph, starts: dict[str, dict[str, Any]], composed: bool, run_dir: Path,
                 namespace: str) -> NodeProcess:
    """Start the nodes with their start-up parameters, one process each or all in one; return the recorder's."""
    if composed:
        params_file = run_dir / "logs" / "composed.params.yaml"
        ns = namespace.rstrip("/")
        params_file.write_text(yaml.safe_dump({f"{ns}/{name}": {"ros__parameters": values}
                                               for name, values in starts.items()}, sort_keys=False))
        return graph.start("composed", "gfvsi_bringup.composed", params_file=params_file,
                           arguments=("--nodes", ",".join(starts)))
    processes = {name: graph.start(name, NODES[name].module, values, arguments=NODES[name].arguments)
                 for name, values in starts.items()}
    return processes[RECORDER]


def _recover(bag: Path, code: int | None, received: int, n_steps: int, namespace: str) -> str:
    """Rebuild the bag of a recorder that died and say what it holds, in one sentence.

    The bag is this run's own (the run checked that none was there before it started its recorder); ``received`` is
    what the recorder had reported.
    """
    try:
        recovered = recover_bag(bag)
    except RecoveryError as error:
        return f"the recorder ended with exit code {code} and its bag cannot be recovered: {error}"
    steps = recovered.counts.get(f"{namespace.rstrip('/')}/{io.MEASUREMENT_TOPIC}", 0)
    how = ("its bag was complete" if recovered.damaged is None else
           f"recover_bag rebuilt {bag} from its complete chunks (the original is in {recovered.damaged})")
    return (f"the recorder ended with exit code {code}; {how}: it holds {steps} of the {n_steps} steps of the run "
            f"(the recorder had reported {received})")


def _drive(
    client: GraphClient,
    graph: Graph,
    scenario: Scenario,
    ts: float,
    controller_nodes: list[str],
    run_dir: Path,
    show: Callable[[str], None],
    warnings: list[RangeWarning],
    started: float,
    on_gate: Callable[[int], None] | None,
    counts: dict[str, int],
) -> RunResult:
    n_steps = total_steps(scenario, ts)
    warn_at: dict[int, list[str]] = {}
    for warning in warnings:
        warn_at.setdefault(event_step(warning.t_s + scenario.warmup, ts), []).append(warning.message)
    reported_trip = False

    def died() -> str | None:
        if death := graph.first_death():
            return death
        nonlocal reported_trip
        if client.trip_reason.startswith(io.STARTUP_FAILED):  # not a trip: the bridge never ran
            return f"the graph did not start: the plant's {client.trip_reason}"
        if client.trip_reason and not reported_trip:
            show(f"  the plant tripped: {client.trip_reason}")
            reported_trip = True
        if client.trip_reason.startswith("watchdog"):  # the plant has stopped for good
            return f"the plant stopped on its watchdog: {client.trip_reason}"
        return None

    client.abort = died
    client.spin_until(lambda: client.held_at(0), 60.0, "the plant to start (hold at step 0)")
    extra = len(controller_nodes) - 1
    matched = {
        client.node.resolve_topic_name(io.MEASUREMENT_TOPIC): (1, 3 + extra),  # -> pll_refgen, controller(s), recorder
        client.node.resolve_topic_name(io.REFERENCE_TOPIC): (1, 2 + extra),  # -> controller(s), recorder
        client.node.resolve_topic_name(io.COMMAND_TOPIC): (1 + extra, 2 + extra),  # -> plant, recorder, the others
    }
    client.spin_until(
        lambda: all(client.node.count_publishers(topic) >= pubs and client.node.count_subscribers(topic) >= subs
                    for topic, (pubs, subs) in matched.items())
        and all(counts.get(f"{name}_publishers", 0) >= 1 for name in ("measurement", "reference", "command")),
        60.0, "every node to be discovered and every topic matched",
    )
    _write_parameters(run_dir / "parameters.yaml", client, (PLANT, REFGEN, *controller_nodes))
    progress = _Progress(n_steps, ts, scenario.warmup, show)
    for message in warn_at.get(0, []):
        show(f"  warning: {message}")
    start = time.monotonic()
    startup = start - started
    show(f"  started in {startup:.1f} s (processes, discovery, matching)")
    for step, changes in _plan(scenario, ts):
        client.set_parameters(PLANT, {"run_until_step": step}, GATE_TIMEOUT_S, show)
        client.spin_until(functools.partial(client.held_at, step), GATE_TIMEOUT_S, f"the plant to reach step {step}",
                          notice=show)
        # Every message of the steps before the gate is in the bag before anything changes.
        client.spin_until(
            functools.partial(_recorded_up_to, counts, step),
            60.0, f"the recorder to hold every message up to step {step}", notice=show,
        )
        for node, values in changes.items():
            if "active" in values:  # a swap lands exactly at the gate, whatever DDS still delivers of the steps before
                values = {**values, "active_from_step": step}
            client.set_parameters(node, values, GATE_TIMEOUT_S, show)
            show(f"  t = {step * ts - scenario.warmup:.4f} s (step {step}): {node} " +
                 ", ".join(f"{key} = {value}" for key, value in values.items()))
        for message in warn_at.get(step, []):
            show(f"  warning: {message}")
        progress(step)
        if on_gate is not None:
            on_gate(step)
    wall = time.monotonic() - start
    exact = {name: counts.get(name) for name in ("measurement", "reference", "command")}
    if any(value != n_steps for value in exact.values()):
        raise GraphError(f"the recorder holds {exact} messages, expected exactly {n_steps} of each")
    return RunResult(run_dir, run_dir / "bag", n_steps, wall, dict(counts), [w.message for w in warnings],
                     startup_s=startup)


def _write_scenario(file: Path, scenario: Scenario, source: Path) -> None:
    data = {
        "duration_s": scenario.duration,
        "controller": scenario.controller,
        "controllers": list(scenario.controllers),
        "warmup_s": scenario.warmup,
        "initial": scenario.initial,
        "events": [e.model_dump(by_alias=True) for e in scenario.events],
        "system": "system.yaml",
    }
    file.write_text(f"# Resolved from {source}\n" + yaml.safe_dump(data, sort_keys=False))


def _copy_system(file: Path, source: Path | None) -> str:
    """Copy the inverter's system file (the shipped one if ``source`` is None) to ``file``; return its path.

    The copy is verbatim, comments and all, after one line saying where it came from; the nodes read the copy, so
    what ran and what the analysis reads are one file.
    """
    origin = source if source is not None else default_parameters_path()
    file.write_text(f"# The run's system file, copied from {origin.resolve()}\n" + origin.read_text())
    return str(file.resolve())


def _write_parameters(file: Path, client: GraphClient, nodes: tuple[str, ...]) -> None:
    """Write every parameter of ``nodes`` as they start (before any event) to ``file``, a standard params file.

    Each node is under its full name, so ``--params-file`` gives a node of the graph, in its namespace, the run's
    values.
    """
    namespace = client.node.get_namespace().rstrip("/")
    data = {f"{namespace}/{name}": {"ros__parameters": client.get_parameters(name)} for name in nodes}
    remap = f" -r __ns:={namespace}" if namespace else ""
    file.write_text(f"# The parameters of the run's nodes as they started; give a node of the graph the same with\n"
                    f"# --ros-args{remap} --params-file {file.name}\n" + yaml.safe_dump(data, sort_keys=True))


def default_out(scenario_file: Path, controller: str | None) -> Path:
    """Return the default run directory, ``runs/<timestamp>-<scenario>-<controller>``."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{stamp}-{scenario_file.stem}-{controller or 'scenario'}"


def main(argv: list[str] | None = None, claim: OutputDir | None = None) -> int:
    """Run the ``run_scenario`` executable; return the exit status (0 done, 1 the run failed, 2 invalid input).

    ``claim`` is ``--out`` claimed already (:mod:`gfvsi_bringup.run_cli`).
    """
    parser = argparse.ArgumentParser(
        prog="run_scenario",
        description=__doc__.split("\n\n")[1].replace("\n", " "),
        epilog="Shipped scenarios, by name or path (src/gfvsi_bringup/scenarios/): case1 .. case3 (the paper's "
        "CASE-1..3), case4_weak_grid, case5_distorted_grid, case6_swap. "
        "Exit status: 0 done, 1 the run failed (the reason is printed), 2 invalid scenario or arguments.",
    )
    parser.add_argument("scenario", type=resolve_scenario,
                        help="scenario YAML (duration, controller, initial, events): a path, or a shipped "
                        "scenario's name such as case3")
    parser.add_argument("--controller", choices=sorted(CONTROLLER_NODES),
                        help="override the scenario's controller (any registered preset)")
    parser.add_argument("--system", metavar="FILE",
                        help="the inverter's system file (inverter_plant's config/system.yaml format) in place of the "
                        "scenario's 'system' (default: that, else the shipped one); every node runs on it, the run "
                        "keeps a copy as system.yaml, and each controller's file must be made for it")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged",
                        help="bridge model (default: averaged)")
    parser.add_argument("--backend", choices=BACKENDS, default="python",
                        help="what computes the step of the presets with a C export (the H-infinity ones): python "
                        "(the runtime, default) or c (the design exported to C, built by gcc, float32 as on the DSP)")
    parser.add_argument("--out", help="run directory, new or empty (default: runs/<timestamp>-<scenario>-<controller>)")
    parser.add_argument("--force", action="store_true",
                        help="write into --out although it holds files (the run's own are overwritten; never a bag)")
    parser.add_argument("--namespace", default="", help="run the graph in this ROS namespace, e.g. /inv1 "
                        "(default: the root namespace)")
    parser.add_argument("--composed", action="store_true",
                        help="run every node in one process on one executor (faster; the same topics and bag) "
                        "instead of one process per node")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, _terminate)
    out = default_out(args.scenario, args.controller) if args.out is None else args.out
    try:
        result = run_scenario(args.scenario, out, args.controller, args.bridge, namespace=args.namespace,
                              composed=args.composed, force=args.force, claim=claim, system=args.system,
                              backend=args.backend)
    except (ScenarioError, ParameterError) as error:
        print(f"run_scenario: invalid scenario: {error}", file=sys.stderr)
        return 2
    except OutputError as error:
        print(f"run_scenario: {error}", file=sys.stderr)
        return 2
    except RunError as error:
        print(f"run_scenario: the run failed: {error}", file=sys.stderr)
        return 1
    print(f"run_scenario: {result.steps} steps simulated in {result.sim_wall_s:.1f} s ({result.steps_per_s:,.0f} "
          f"steps/s) of {result.wall_s:.1f} s in all (start-up {result.startup_s:.1f} s); bag: {result.bag}, "
          f"record: {result.out / 'run.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
