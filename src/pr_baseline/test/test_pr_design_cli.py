"""``pr_design`` derives its spec from the system file and recommends only a stable design, written as valid YAML.

Facts checked: on Table I the derived crossover is the paper's 1.5 kHz and the check points span its 0-0.53 mH box;
on a 5 kVA, 230 V / 50 Hz / 10 kHz plant they follow its f_sw and its 0-3 mH box; there no PR meets the spec (its
LCL resonance crosses f_sw / 6 inside the box), so pr_design recommends the highest crossover whose loop keeps the
modulus margin of the 6 dB gain-margin floor at every check point; with nothing to recommend it writes nothing and
exits 1; with --yaml its stdout is the gains alone, a gains file stamped for the system.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from inverter_plant import load_parameters
from inverter_plant.parameters import default_parameters_path
from inverter_plant.sampled_loop import analyse_loop
from pr_baseline import design_cli
from pr_baseline.controller import linear_law
from pr_baseline.design import CHECK_POINTS, DesignResult, Spec, si_bound
from pr_baseline.design_cli import main
from pr_baseline.gains import load_gains
from pr_baseline.loop import analyse

TABLE_I = load_parameters()
OTHER_FILE = Path(default_parameters_path()).with_name("system_5kva_230v_50hz.yaml")
OTHER = load_parameters(OTHER_FILE)


def test_the_spec_follows_the_plant() -> None:
    spec = Spec().for_plant(TABLE_I)
    assert spec.crossover_hz == 1500.0
    assert spec.l_th_values == pytest.approx(tuple(np.linspace(0.0, 5.3e-4, CHECK_POINTS)), rel=1e-15)
    spec = Spec().for_plant(OTHER)
    assert spec.crossover_hz == pytest.approx(750.0, rel=1e-15)  # 3/40 of 10 kHz
    assert spec.l_th_values == pytest.approx(tuple(np.linspace(0.0, 3.0e-3, CHECK_POINTS)), rel=1e-15)
    given = Spec(crossover_hz=800.0, l_th_values=(0.0, 1e-3)).for_plant(OTHER)
    assert (given.crossover_hz, given.l_th_values) == (800.0, (0.0, 1e-3))


@pytest.mark.slow
def test_short_of_the_spec_the_robust_pr_keeps_the_gain_margin_floor_at_the_bridge(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The 5 kVA unit: the PM spec is missed at the stiff grid (the undamped resonance at 1.84 kHz, above f_sw / 6 =
    1.67 kHz, crosses |L| = 1 near -180 deg), and the recommended loop is stable over the box (11 L_Th x both R_Th
    ends) with peak |S_i| <= 2.005 at every check point, hence a gain margin of at least 6 dB at the bridge there."""
    out = tmp_path / "gains.yaml"
    assert main(["--system", str(OTHER_FILE), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "recommended: robust PR" in printed and "across f_sw / 6 = 1667 Hz" in printed
    gains = load_gains(out, plant=OTHER)
    spec = Spec().for_plant(OTHER)
    assert analyse(OTHER, gains, 0.0).margins.pm_deg < spec.pm_deg
    law = linear_law(gains, OTHER.omega0, OTHER.ts, OTHER.c_f)
    for l_th in spec.l_th_values:
        point = analyse_loop(OTHER, law, l_th, 0.0)
        assert point.si_peak <= si_bound(spec) and point.gm_db >= spec.gm_floor_db
    for l_th in np.linspace(0.0, 3.0e-3, 11):
        for r_th in OTHER.r_th_range:
            assert analyse(OTHER, gains, float(l_th), r_th).stable
    # a crossover well above the fundamental's resonator, below the spec's
    assert 20.0 < gains.kp / (2.0 * np.pi * (OTHER.l_f + OTHER.l_g)) < spec.crossover_hz


def test_nothing_stable_is_not_recommended_and_nothing_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    spec = Spec().for_plant(TABLE_I)
    monkeypatch.setattr(design_cli, "design", lambda *_args, **_kwargs: DesignResult(spec, (), None, ("none",)))
    out = tmp_path / "gains.yaml"
    assert main(["--out", str(out)]) == 1
    assert not out.exists()
    assert "nothing recommended" in capsys.readouterr().err


def test_a_papers_recipe_has_its_own_spec(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as refused:
        main(["--recipe", "pr_paper", "--crossover", "100"])
    assert refused.value.code == 2 and "has its own spec" in capsys.readouterr().err


@pytest.mark.slow
def test_yaml_output_is_the_gains_alone_and_stable_on_its_box(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    """Table I, the paper's PR recipe range (100 Hz): stdout parses as a gains file made for Table I."""
    assert main(["--crossover", "100", "--yaml", "--out", str(tmp_path / "gains.yaml")]) == 0
    printed = capsys.readouterr().out
    assert yaml.safe_load(printed) == yaml.safe_load((tmp_path / "gains.yaml").read_text())
    gains = load_gains(tmp_path / "gains.yaml", plant=TABLE_I)
    assert gains.design_box is not None and gains.design_box.l_th == (0.0, 5.3e-4)
    for l_th in Spec().for_plant(TABLE_I).l_th_values:
        assert analyse(TABLE_I, gains, l_th).stable
