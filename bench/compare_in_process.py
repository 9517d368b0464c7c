"""Every shipped scenario on the in-process loop, here and in another checkout: the samples must agree.

``python bench/compare_in_process.py --baseline DIR`` runs each scenario of ``src/gfvsi_bringup/scenarios`` with each
preset of the two trees' registries that both have (and with the scenario's own controllers when it swaps), and each
shipped feeder on the fleet loop, once with this tree's code and once with DIR's (a worktree of another commit, e.g.
``git worktree add --detach /tmp/base main``), each tree in a child process of the same interpreter with its own
``src/*`` and ``scripts`` first on ``PYTHONPATH``; the two children alternate, one run each in turn, so both see the
same load. Prints per run the largest difference of each sampled signal (A, V) and the two loops' steps per second,
and the ratio of the trees' total steps/s. Exit code 1 if a difference exceeds ``--tolerance`` (A or V).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent.parent
SIGNALS = ("i_inv", "v_pcc", "i_l", "i_ref", "v_inv")

_CHILD = r"""
import json, sys, time
from pathlib import Path
import numpy as np
from gfvsi_bringup.nodes import PRESETS
from gfvsi_bringup.scenario import ScenarioError
from gfvsi_bringup.scenario_file import load_scenario_file
from gfvsi_tools.in_process import simulate_scenario

print(json.dumps(list(PRESETS)), flush=True)
for line in sys.stdin:
    job = json.loads(line)
    try:
        start = time.perf_counter()
        if job["kind"] == "fleet":
            from gfvsi_bringup.feeder import load_feeder
            from gfvsi_bringup.scenario import resolve_scenario
            from gfvsi_tools.fleet import simulate_fleet
            feeder = load_feeder(job["file"])
            scenario = load_scenario_file(resolve_scenario(job["scenario"]), feeder.presets[0], feeder.units[0].params)
            runs = simulate_fleet(scenario, feeder.presets, lines=feeder.lines, units=feeder.units,
                                  connect_at_s=feeder.connect_at_s, l_th=feeder.l_th, r_th=feeder.r_th)
        else:
            scenario = load_scenario_file(job["file"], job["presets"][0] if len(job["presets"]) == 1 else None)
            runs = [simulate_scenario(scenario, job["presets"])]
        wall = time.perf_counter() - start
    except (ScenarioError, ValueError) as error:
        print(json.dumps({"refused": str(error).splitlines()[0]}), flush=True)
        continue
    out = job["out"]
    arrays = {}
    for k, run in enumerate(runs):
        for name in ("i_inv", "v_pcc", "i_l", "i_ref", "v_inv"):
            arrays[f"{k}_{name}"] = getattr(run.data, name)
        arrays[f"{k}_true_i_inv"] = run.true_i_inv
    np.savez(out, **arrays)
    steps = sum(len(run.data.t) for run in runs)
    print(json.dumps({"steps": steps, "wall_s": wall, "active": [r.active for r in runs]}), flush=True)
"""


class Tree:
    """A child process running one checkout's code."""

    def __init__(self, root: Path) -> None:
        packages = [str(p) for p in sorted((root / "src").iterdir()) if (p / "setup.py").is_file()]
        path = [*packages, str(root / "scripts")]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
        self.root = root
        self.process = subprocess.Popen([sys.executable, "-c", _CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True, env=env, cwd=root)
        self.presets: list[str] = json.loads(self._line())

    def _line(self) -> str:
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError(f"the child of {self.root} ended")
        return line

    def run(self, job: dict[str, Any]) -> dict[str, Any]:
        assert self.process.stdin is not None
        self.process.stdin.write(json.dumps(job) + "\n")
        self.process.stdin.flush()
        result: dict[str, Any] = json.loads(self._line())
        return result

    def close(self) -> None:
        assert self.process.stdin is not None
        self.process.stdin.close()
        self.process.wait(60)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, required=True, help="the other checkout (a worktree)")
    parser.add_argument("--tolerance", type=float, default=1e-9, help="largest difference allowed, A or V")
    parser.add_argument("--out", type=Path, default=Path("/tmp/compare_in_process"), help="scratch folder")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    mine, base = Tree(HERE), Tree(args.baseline.resolve())
    presets = [p for p in mine.presets if p in base.presets]
    scenarios = sorted((HERE / "src/gfvsi_bringup/scenarios").glob("*.yaml"))
    jobs: list[dict[str, Any]] = []
    for file in scenarios:
        own = yaml.safe_load(file.read_text()).get("controllers")
        for chosen in [[p] for p in presets] + ([own] if own else []):
            jobs.append({"kind": "scenario", "file": str(file), "presets": chosen,
                         "name": f"{file.stem}:{'+'.join(chosen)}"})
    for file in sorted((HERE / "src/gfvsi_bringup/feeders").glob("*.yaml")):
        jobs.append({"kind": "fleet", "file": str(file), "scenario": "fleet_rated", "presets": [],
                     "name": f"fleet {file.stem}"})
    worst, steps, walls = 0.0, {"mine": 0, "base": 0}, {"mine": 0.0, "base": 0.0}
    print(f"{'run':40s} {'max |diff| i_inv i_l (A) / v_pcc v_inv (V) / i_ref (A)':>58s}  steps/s here, base")
    for job in jobs:
        results = {}
        for tag, tree in (("mine", mine), ("base", base)):
            results[tag] = tree.run(job | {"out": str(args.out / f"{tag}.npz")})
        if "refused" in results["mine"] or "refused" in results["base"]:
            same = ("refused" in results["mine"]) == ("refused" in results["base"])
            print(f"{job['name']:40s} refused {'by both' if same else 'BY ONE ONLY'}: "
                  f"{results['mine'].get('refused') or results['base'].get('refused')}")
            worst = worst if same else float("inf")
            continue
        a, b = np.load(args.out / "mine.npz"), np.load(args.out / "base.npz")
        if set(a.files) != set(b.files) or any(a[key].shape != b[key].shape for key in a.files):
            print(f"{job['name']:40s} DIFFERENT SHAPES")
            worst = float("inf")
            continue
        diffs = {key: float(np.max(np.abs(a[key] - b[key]))) if a[key].size else 0.0 for key in a.files}
        by_signal = {name: max(v for k, v in diffs.items() if k.split("_", 1)[1] == name)
                     for name in (*SIGNALS, "true_i_inv")}
        worst = max(worst, *by_signal.values())
        active = "" if results["mine"]["active"] == results["base"]["active"] else "  ACTIVE CONTROLLERS DIFFER"
        worst = float("inf") if active else worst
        rates = [results[tag]["steps"] / results[tag]["wall_s"] for tag in ("mine", "base")]
        for tag in ("mine", "base"):
            steps[tag] += results[tag]["steps"]
            walls[tag] += results[tag]["wall_s"]
        print(f"{job['name']:40s} {by_signal['i_inv']:9.2e} {by_signal['i_l']:9.2e} / {by_signal['v_pcc']:9.2e} "
              f"{by_signal['v_inv']:9.2e} / {by_signal['i_ref']:9.2e}   {rates[0]:8,.0f} {rates[1]:8,.0f}{active}")
    mine.close()
    base.close()
    ratio = (steps["mine"] / walls["mine"]) / (steps["base"] / walls["base"])
    print(f"largest difference {worst:.3e} (tolerance {args.tolerance:g}); in-process loop steps/s here / base "
          f"{ratio:.3f} ({steps['mine']} steps each; load {os.getloadavg()[0]:.2f} at the end, "
          f"{time.strftime('%H:%M:%S')})")
    return 0 if worst <= args.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
