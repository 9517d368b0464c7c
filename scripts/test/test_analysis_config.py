"""config/analysis.yaml: the shipped settings load; a bad file is refused naming every bad key with its line."""

from __future__ import annotations

from pathlib import Path

import pytest

from gfvsi_tools.analysis.config import DEFAULT_CONFIG_PATH, ConfigError, load_analysis_config


def test_shipped_settings_load() -> None:
    config = load_analysis_config()
    assert (config.window_cycles, config.max_order, config.settling_bands_pct) == (12, 50, (5.0, 2.0))
    assert config.harmonic_limit_pct(5) == 4.0 and config.harmonic_limit_pct(4) == 1.0


def test_every_bad_key_is_named_with_its_line(tmp_path: Path) -> None:
    text = DEFAULT_CONFIG_PATH.read_text()
    for old, new in (("min_window_cycles: 2", "min_window_cycles: 2.5"),
                     ("bands_pct: [5.0, 2.0]", "bands_pct: [5.0, 200]"), ("min_cycles: 4", "min_cycle: 4")):
        assert old in text
        text = text.replace(old, new)
    file = tmp_path / "analysis.yaml"
    file.write_text(text)
    with pytest.raises(ConfigError) as error:
        load_analysis_config(file)
    lines = text.splitlines()
    problems = error.value.problems
    assert [p.split(": ")[1] for p in problems] == ["harmonics.min_window_cycles", "settling.bands_pct[1]",
                                                     "oscillation.min_cycles", "oscillation.min_cycle"]
    assert problems[0] == f"{file}:{lines.index('  min_window_cycles: 2.5') + 1}: harmonics.min_window_cycles: " \
                          "must be an integer, got 2.5"
    assert "must be in (0, 100), got 200" in problems[1]


def test_a_harmonic_order_without_a_limit_is_refused(tmp_path: Path) -> None:
    file = tmp_path / "analysis.yaml"
    file.write_text(DEFAULT_CONFIG_PATH.read_text().replace("max_order: 50", "max_order: 60"))
    with pytest.raises(ConfigError, match=r"no band covers harmonic order\(s\) \[51, 52, .*60\]"):
        load_analysis_config(file)
