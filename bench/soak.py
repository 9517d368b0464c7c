"""``make soak``: a long run through the real graph with events every 0.5 s; no lost step, no memory growth.

The scenario (written to the run directory) alternates the load set-point and the grid inductance every
``--event-period`` s of simulated time for ``--duration`` s (60 s: 1.2 M steps), with the graph composed in one
process (``--separate``: one process per node). The runner already refuses a bag that does not hold exactly one
measurement, reference and command per step; this script also samples every ``--every`` s of wall clock the resident
memory of each node process and the steps/s since the last sample, and exits 1 if a step was lost or a process's
memory at the end exceeds its first sample after ``--every`` s by more than ``--max-growth`` (10 %).
"""

from __future__ import annotations

import argparse
import json
import threading
import time
from collections import defaultdict
from pathlib import Path

import yaml

from gfvsi_bringup.runner import RunError, run_scenario
from gfvsi_tools.analysis.bag_reader import read_run
from inverter_plant import load_parameters


def scenario(duration_s: float, event_period_s: float) -> dict:
    """Events every ``event_period_s``: rated / half load and L_Th 0.1 mH / the top of the system's box in turn."""
    params = load_parameters()
    rated = params.pf * params.s_rated
    events = []
    for k, t in enumerate(x * event_period_s for x in range(1, int(duration_s / event_period_s))):
        if k % 2 == 0:
            events.append({"t_s": round(t, 6), "node": "pll_refgen", "parameter": "p_ref",
                           "value": 0.5 * rated if k % 4 == 0 else rated})
        else:
            events.append({"t_s": round(t, 6), "node": "inverter_plant", "parameter": "l_th",
                           "value": params.l_th_range[1] if k % 4 == 1 else 1.0e-4})
    return {"duration_s": duration_s, "controller": "hinf", "warmup_s": 0.0,
            "initial": {"inverter_plant": {"l_th": 1.0e-4}, "pll_refgen": {"p_ref": rated, "q_ref": 0.0}},
            "events": events}


def _children() -> list[int]:
    pids = []
    for task in Path("/proc/self/task").iterdir():
        pids += [int(pid) for pid in (task / "children").read_text().split()]
    return pids


def _sample(stop: threading.Event, samples: dict[str, list[tuple[float, float]]], every_s: float,
            gate: list[tuple[float, int]], rates: list[tuple[float, float]]) -> None:
    """RSS (MiB) of every child process by its module, and the steps/s between samples, every ``every_s``."""
    start = time.monotonic()
    last = (start, 0)
    while not stop.wait(every_s):
        if gate:
            now, step = gate[-1]
            if now > last[0]:
                rates.append((now - start, (step - last[1]) / (now - last[0])))
                last = (now, step)
        for pid in _children():
            try:
                cmdline = Path(f"/proc/{pid}/cmdline").read_text().split("\0")
                status = Path(f"/proc/{pid}/status").read_text()
            except OSError:
                continue
            name = cmdline[2] if len(cmdline) > 2 and cmdline[1] == "-m" else cmdline[0]
            if name.startswith("/") or not name:
                continue  # not a node (e.g. the fastdds tool)
            rss_kib = next((int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS:")), None)
            if rss_kib is not None:  # an exiting process has no resident set any more
                samples[name].append((time.monotonic() - start, rss_kib / 1024.0))


def main(argv: list[str] | None = None) -> int:
    """Run the soak; see the module docstring."""
    parser = argparse.ArgumentParser(prog="soak", description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="simulated s (default 60)")
    parser.add_argument("--event-period", type=float, default=0.5, help="s between events (default 0.5)")
    parser.add_argument("--max-growth", type=float, default=0.10,
                        help="allowed RSS growth per process after the first sample, fraction (default 0.10)")
    parser.add_argument("--every", type=float, default=5.0, help="wall-clock s between samples (default 5)")
    parser.add_argument("--separate", action="store_true", help="one process per node instead of composed")
    parser.add_argument("--out", type=Path, default=Path("runs") / time.strftime("%Y%m%d-%H%M%S-soak"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    file = args.out / "soak.yaml"
    file.write_text(yaml.safe_dump(scenario(args.duration, args.event_period), sort_keys=False))
    samples: dict[str, list[tuple[float, float]]] = defaultdict(list)
    gate: list[tuple[float, int]] = []
    rates: list[tuple[float, float]] = []
    stop = threading.Event()
    sampler = threading.Thread(target=_sample, args=(stop, samples, args.every, gate, rates), daemon=True)
    sampler.start()
    try:
        result = run_scenario(file, args.out / "run", show=print, composed=not args.separate,
                              on_gate=lambda step: gate.append((time.monotonic(), step)))
    except RunError as error:
        print(f"soak: the run failed: {error}")
        return 1
    finally:
        stop.set()
        sampler.join()
    steps = read_run(result.bag).step
    lost = result.steps - steps.size
    print(f"soak: {result.steps} steps ({args.duration:g} s simulated) in {result.wall_s:.0f} s "
          f"({result.steps_per_s:,.0f} steps/s, {'separate processes' if args.separate else 'composed'}); bag holds "
          f"{steps.size} contiguous steps, lost {lost}")
    print("  steps/s every sample: " + ", ".join(f"{rate:,.0f}" for _, rate in rates))
    worst = 0.0
    for name, series in sorted(samples.items()):
        if len(series) < 2:
            continue
        first, late = series[0][1], series[-1][1]
        worst = max(worst, late / first - 1.0)
        print(f"  {name:<28} RSS {first:7.1f} MiB at {series[0][0]:.0f} s -> {late:7.1f} MiB at {series[-1][0]:.0f} s "
              f"({late / first - 1.0:+.1%}); samples " + ", ".join(f"{rss:.0f}" for _, rss in series))
    ok = lost == 0 and worst <= args.max_growth
    print(f"soak: {'pass' if ok else 'FAIL'} (no lost step; growth <= {args.max_growth:.0%} per process)")
    (args.out / "soak.json").write_text(json.dumps({
        "steps": result.steps, "lost": lost, "steps_per_s": result.steps_per_s, "composed": not args.separate,
        "rates": rates, "rss_mib": samples, "worst_growth": worst, "pass": ok}, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
