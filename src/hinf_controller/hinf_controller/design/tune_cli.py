"""``hinf_tune``: tune the default robust controller over the grid box and write its design file."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import MISSING, fields
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from pydantic import Field, create_model, model_validator

from gfvsi_common.config import ConfigModel, load_model, shipped_config
from gfvsi_common.design_box import DesignBox
from gfvsi_common.outdir import OutputDirError, claim_output_dir
from inverter_plant import SystemParameters, load_parameters
from inverter_plant.identity import plant_stamp, system_folder

from ..design_file import ScheduleSettings, ScheduleSpec, save_design
from .config import DesignConfigError
from .feedforward import ShapingGrid, scheduled_design, shaped_taps, shaping_grid
from .observer_design import ObserverGains, build_design, design_figures, tune

DEFAULT_TUNING = shipped_config("hinf_controller", "hinf_tuning.yaml")

NonNegative = Annotated[float, Field(ge=0.0)]
Points = Annotated[list[NonNegative], Field(min_length=1)]

#: The start gains: every field of ObserverGains, a number each (required unless the field has a default: l_ff,
#: tau_ff), but ff_taps, a list of numbers (default empty). Built at run time, so a type checker sees Any.
if TYPE_CHECKING:
    StartGains = Any
else:
    StartGains = create_model("StartGains", __base__=ConfigModel, **{
        f.name: (list[float], []) if f.name == "ff_taps" else (float, ... if f.default is MISSING else f.default)
        for f in fields(ObserverGains)})


class FeedforwardShaping(ConfigModel):
    """``ff_shaping``: the arguments of :func:`.feedforward.shaped_taps` (see ``config/hinf_tuning.yaml``).

    ``l_th_h`` and ``highpass_hz`` left out are derived (:func:`.feedforward.shaping_grid`).
    """

    n_taps: int = Field(12, ge=1)
    weak_weight: float = Field(2.0, gt=0.0)
    ring_weight: float = Field(2.0, ge=0.0)
    ridge: float = Field(10.0, ge=0.0)
    l_th: Points | None = Field(None, alias="l_th_h")
    highpass_hz: float | None = Field(None, gt=0.0)

    def grid(self, params: SystemParameters, tuning: Tuning) -> ShapingGrid:
        """Return the shaping grid of this tuning on ``params`` (its box, its schedule's weak threshold)."""
        return shaping_grid(params, tuning.l_th_box, tuning.r_th_box,
                            weak_from=None if tuning.schedule is None else tuning.schedule.weak_from,
                            l_th=self.l_th, highpass_hz=self.highpass_hz)

    def taps(self, params: SystemParameters, tuning: Tuning, gains: ObserverGains) -> tuple[float, ...]:
        """:func:`.feedforward.shaped_taps` of ``gains`` as this shaping asks."""
        return shaped_taps(params, gains, self.grid(params, tuning), n_taps=self.n_taps,
                           weak_weight=self.weak_weight, ring_weight=self.ring_weight, ridge=self.ridge)


class Tuning(ConfigModel):
    """The content of a tuning file (see ``config/hinf_tuning.yaml`` for each meaning)."""

    plant: str | None
    si_bound: float = Field(gt=0.0)
    l_th_box: Points = Field(alias="l_th_box_h")
    r_th_box: Points = Field(alias="r_th_box_ohm")
    l_th_perf: Points = Field(alias="l_th_perf_h")
    harmonics_pu: dict[Annotated[int, Field(ge=2)], NonNegative]
    restarts: int = Field(ge=0)
    evaluations: int = Field(ge=1)
    seed: int
    sag_weight: float = Field(1.0, gt=0.0)
    zeta_floor: float = Field(0.0, ge=0.0, lt=1.0)
    si_weight: float = Field(30.0, gt=0.0)
    jump_weight: float = Field(0.0, ge=0.0)
    jump_tail_weight: float = Field(0.0, ge=0.0)
    ff_shaping: FeedforwardShaping | None = None
    schedule: ScheduleSpec | None = None
    start: StartGains

    @model_validator(mode="after")
    def _shaping_has_a_feedforward(self) -> Tuning:
        if self.ff_shaping is not None:
            if self.start.l_ff == 0.0 or self.start.tau_ff != 0.0:
                raise ValueError("ff_shaping needs start.l_ff > 0 and no start.tau_ff (it shapes that feed-forward)")
            if self.start.ff_taps:
                raise ValueError("give either start.ff_taps or ff_shaping (which computes them), not both")
        taps = self.ff_shaping.n_taps if self.ff_shaping is not None else len(self.start.ff_taps)
        if self.schedule is not None and taps < 2:
            raise ValueError("schedule needs a shaped feed-forward to switch from (at least two taps): ff_shaping "
                             "with n_taps >= 2, or start.ff_taps")
        return self

    @property
    def start_gains(self) -> ObserverGains:
        """:attr:`start` as the gains of :mod:`.observer_design`."""
        return ObserverGains(**self.start.model_dump())

    @property
    def design_box(self) -> DesignBox:
        """The grid the tuning weighs: the span of :attr:`l_th_box` and :attr:`r_th_box`."""
        return DesignBox(l_th=(min(self.l_th_box), max(self.l_th_box)),
                         r_th=(min(self.r_th_box), max(self.r_th_box)))


def load_tuning(path: str | Path | None = None) -> Tuning:
    """Read and check a tuning file (all problems at once); the shipped ``config/hinf_tuning.yaml`` by default.

    Raises
    ------
    DesignConfigError
        Naming the file, and the line and key of every problem.
    """
    return load_model(path if path is not None else DEFAULT_TUNING, Tuning, "tuning file", DesignConfigError)


_HEADER = """\
Default current controller (preset hinf): the robust observer-based design of
hinf_controller.design.observer_design, tuned for the grid box of {tuning};
discrete, Ts = {ts_us:g} us; inputs i_ref, i_inv (A) and v_pcc (V); a schedule runs its single-tap weak-grid
realisation while the online L_Th estimate reads a weak grid. Written by `hinf_tune{options} --out DIR` and copied
here from DIR/hinf_design.yaml; `provenance` holds the gains and the figures the tuning weighs.
Rebuild exactly:  hinf_tune{options} --out /tmp/tune --no-search && cp /tmp/tune/hinf_design.yaml {target}"""
#: what the header adds for Table I's shipped design (its tests)
_TABLE_I_TESTS = ("(test_default_design_robustness.py verifies the file over the box, test_feedforward_shaping.py "
                  "that it is rebuilt.)")


def _header(args: argparse.Namespace, params: SystemParameters) -> str:
    """Return the design file's header: what it is, and the command that rebuilds it (its tuning and system)."""
    if args.config is None and args.system is None:
        return _HEADER.format(tuning="config/hinf_tuning.yaml", ts_us=params.ts * 1e6, options="",
                              target="config/hinf_design.yaml") + "\n" + _TABLE_I_TESTS
    tuning = _repo_relative(str(args.config if args.config is not None else DEFAULT_TUNING))
    options = f" --config {tuning}" + ("" if args.system is None else f" --system {_repo_relative(str(args.system))}")
    target = ("config/hinf_design.yaml" if args.system is None
              else _repo_relative(str(system_folder(args.system) / "hinf_design.yaml")))
    return _HEADER.format(tuning=tuning, ts_us=params.ts * 1e6, options=options, target=target)


def _repo_relative(path: str) -> str:
    """``path`` from ``src/`` on when it lies in a source tree (the shipped file), else as given."""
    parts = Path(path).parts
    return str(Path(*parts[parts.index("src"):])) if "src" in parts else path


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hinf_tune",
        description="Tune the default robust current controller (observer-based, internal model, band-pass PCC "
                    "feed-forward) for the whole grid box and write hinf_design.yaml for the hinf_controller node. "
                    "Takes several minutes (progress is printed).")
    parser.add_argument("--out", required=True,
                        help="output directory, new or empty (hinf_design.yaml, report.json)")
    parser.add_argument("--force", action="store_true", help="write into --out although it holds files")
    parser.add_argument("--config", type=Path, default=None,
                        help="tuning YAML (default: the shipped config/hinf_tuning.yaml)")
    parser.add_argument("--system", type=Path, default=None, metavar="FILE",
                        help="the inverter's system file, in place of the tuning file's 'plant' (default: that, else "
                             "the shipped one); the design is stamped with it and refused on any other")
    parser.add_argument("--no-search", action="store_true",
                        help="build the design from the start gains (no optimisation); the taps of ff_shaping and "
                             "the schedule are still added as the file says")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hinf_tune``: tune, write ``hinf_design.yaml`` and ``report.json``; return 0, or 2 for a bad input file."""
    args = _parser().parse_args(argv)
    try:
        config = load_tuning(args.config)
        params = load_parameters(args.system if args.system is not None else config.plant)
    except ValueError as error:
        print(f"hinf_tune: {error}", file=sys.stderr)
        return 2
    try:  # the probe follows from the plant: refused now, not after the search, if it cannot run on it
        schedule = None if config.schedule is None else config.schedule.resolve(params.f0, params.ts)
    except ValueError as error:
        print(f"hinf_tune: {args.config or DEFAULT_TUNING}: schedule.probe: {error}", file=sys.stderr)
        return 2
    try:  # claimed before the search, so a folder in use or with files is refused at once
        claim = claim_output_dir(args.out, "hinf_tune", force=args.force)
    except OutputDirError as error:
        print(f"hinf_tune: {error}", file=sys.stderr)
        return 2
    with claim:
        return _tune(args, config, params, schedule, claim.path)


def _tune(args: argparse.Namespace, config: Any, params: Any, schedule: ScheduleSettings | None, out: Path) -> int:
    started = time.perf_counter()
    figures: dict[str, Any] | None = None
    if args.no_search:
        gains = config.start_gains
    else:
        gains, figures = tune(params, config.start_gains, si_bound=config.si_bound, l_th_box=config.l_th_box,
                              r_th_box=config.r_th_box, l_th_perf=config.l_th_perf, harmonics_pu=config.harmonics_pu,
                              restarts=config.restarts, evaluations=config.evaluations, seed=config.seed,
                              sag_weight=config.sag_weight, zeta_floor=config.zeta_floor,
                              si_weight=config.si_weight, jump_weight=config.jump_weight,
                              jump_tail_weight=config.jump_tail_weight)
    if config.ff_shaping is not None:  # after the search, for the feedback it ended with
        gains = dataclasses.replace(gains, ff_taps=config.ff_shaping.taps(params, config, gains))
        figures = None  # the search's are of the single tap
    if figures is None:
        figures = design_figures(params, build_design(params, gains), config.l_th_box, config.r_th_box,
                                 config.l_th_perf, config.harmonics_pu)
    source = args.config if args.config is not None else DEFAULT_TUNING
    provenance = {"tuning_file": _repo_relative(str(source)), "figures": figures,
                  "tuning_s": round(time.perf_counter() - started, 1)}
    design = (build_design(params, gains, provenance) if schedule is None
              else scheduled_design(params, gains, schedule, provenance))
    design = dataclasses.replace(design, design_box=config.design_box, plant=plant_stamp(params))
    save_design(out / "hinf_design.yaml", design, header=_header(args, params))
    (out / "report.json").write_text(json.dumps({"figures": figures, "order": design.order}, indent=2))
    print(f"hinf_tune: order {design.order}, figures {json.dumps(figures)} -> {out / 'hinf_design.yaml'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
