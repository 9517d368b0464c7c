"""``hinf_tune``: tune the default robust controller over the grid box and write its design file."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gfvsi_common.config import read_yaml, shipped_config
from inverter_plant import load_parameters

from ..design_file import save_design
from .config import DesignConfigError
from .observer_design import ObserverGains, build_design, design_figures, tune

_KEYS = ("plant", "si_bound", "l_th_box", "r_th_box", "l_th_perf", "harmonics_pu", "restarts", "evaluations", "seed",
         "start")


def load_tuning(path: str | Path | None = None) -> dict[str, Any]:
    """Read and check a tuning file (all problems at once); the shipped ``config/hinf_tuning.yaml`` by default."""
    file = Path(path) if path is not None else shipped_config("hinf_controller", "hinf_tuning.yaml")
    data = read_yaml(file, "tuning file", DesignConfigError)
    problems = []
    if not isinstance(data, dict):
        raise DesignConfigError(f"{file}: expected a mapping with keys {list(_KEYS)}")
    problems += [f"unknown key '{k}'" for k in data if k not in _KEYS]
    problems += [f"missing key '{k}'" for k in _KEYS if k not in data]
    start = data.get("start")
    names = set(ObserverGains.__dataclass_fields__)
    if isinstance(start, dict):
        problems += [f"start: unknown gain '{k}'" for k in start if k not in names]
        problems += [f"start: missing gain '{k}'" for k in names if k not in start]
        problems += [f"start.{k} must be a number, got {v!r}" for k, v in start.items()
                     if isinstance(v, bool) or not isinstance(v, (int, float))]
    elif start is not None:
        problems.append("'start' must map gain names to numbers")
    for key in ("l_th_box", "r_th_box", "l_th_perf"):
        value = data.get(key)
        if value is not None and (not isinstance(value, list) or not value
                                  or any(isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0
                                         for v in value)):
            problems.append(f"'{key}' must be a non-empty list of numbers >= 0")
    harmonics = data.get("harmonics_pu")
    if harmonics is not None and (not isinstance(harmonics, dict) or any(
            not isinstance(h, int) or isinstance(a, bool) or not isinstance(a, (int, float)) or a < 0
            for h, a in harmonics.items())):
        problems.append("'harmonics_pu' must map harmonic orders to amplitudes >= 0 (fractions of the fundamental)")
    if problems:
        raise DesignConfigError(f"{file}: " + "; ".join(problems))
    data["start"] = ObserverGains(**{k: float(v) for k, v in start.items()})
    data["path"] = str(file)
    return data


def _repo_relative(path: str) -> str:
    """``path`` from ``src/`` on when it lies in a source tree (the shipped file), else as given."""
    parts = Path(path).parts
    return str(Path(*parts[parts.index("src"):])) if "src" in parts else path


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hinf_tune",
        description="Tune the default robust current controller (observer-based, internal model, band-pass PCC "
                    "feed-forward) for the whole grid box and write design.yaml for the hinf_controller node. "
                    "Takes several minutes (progress is printed).")
    parser.add_argument("--out", required=True, type=Path, help="output directory (design.yaml, report.json)")
    parser.add_argument("--config", type=Path, default=None,
                        help="tuning YAML (default: the shipped config/hinf_tuning.yaml)")
    parser.add_argument("--no-search", action="store_true",
                        help="build the design from the start gains only (no optimisation)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        config = load_tuning(args.config)
        params = load_parameters(config["plant"])
    except ValueError as error:
        print(f"hinf_tune: {error}", file=sys.stderr)
        return 2
    started = time.perf_counter()
    harmonics = {int(h): float(a) for h, a in config["harmonics_pu"].items()}
    if args.no_search:
        gains = config["start"]
        figures = design_figures(params, build_design(params, gains), config["l_th_box"], config["r_th_box"],
                                 config["l_th_perf"], harmonics)
    else:
        gains, figures = tune(params, config["start"], si_bound=config["si_bound"], l_th_box=config["l_th_box"],
                              r_th_box=config["r_th_box"], l_th_perf=config["l_th_perf"], harmonics_pu=harmonics,
                              restarts=config["restarts"], evaluations=config["evaluations"], seed=config["seed"])
    design = build_design(params, gains, {"tuning_file": _repo_relative(config["path"]), "figures": figures,
                                          "tuning_s": round(time.perf_counter() - started, 1)})
    args.out.mkdir(parents=True, exist_ok=True)
    save_design(args.out / "design.yaml", design)
    (args.out / "report.json").write_text(json.dumps({"figures": figures, "order": design.order}, indent=2))
    print(f"hinf_tune: order {design.order}, figures {json.dumps(figures)} -> {args.out / 'design.yaml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
