"""``pr_design`` derives its spec from the system file and recommends only a stable design, written as valid YAML.

Facts checked: on Table I the derived crossover is the paper's 1.5 kHz and the check points span its 0-0.53 mH box;
on a 5 kVA, 230 V / 50 Hz / 10 kHz plant they follow its f_sw and its 0-3 mH box; there, at the default spec, no
option is stable with positive margins (the damped PR at 750 Hz is stable with PM -0.9 deg), so pr_design writes
nothing and exits 1; with --yaml its stdout is the gains alone, a gains file stamped for the system.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from inverter_plant import load_parameters
from inverter_plant.parameters import default_parameters_path
from pr_baseline.design import CHECK_POINTS, Spec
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
def test_no_stable_option_is_not_recommended(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "gains.yaml"
    assert main(["--system", str(OTHER_FILE), "--out", str(out)]) == 1
    assert not out.exists()
    assert "nothing recommended" in capsys.readouterr().err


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
