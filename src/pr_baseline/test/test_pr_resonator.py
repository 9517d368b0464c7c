"""Resonator discretisation at 20 kHz: prewarped Tustin keeps the peaks at h * f0, plain Tustin pulls them down."""

from __future__ import annotations

import math

import pytest

from inverter_plant import load_parameters
from pr_baseline.resonator import biquad, discretise, peak_frequency, resonator

PARAMS = load_parameters()
CUTOFF = 5.0  # rad/s, the shipped cut-off


@pytest.mark.parametrize("order", [1, 3, 5, 7])
def test_prewarped_tustin_keeps_the_peak(order):
    f_h = order * PARAMS.f0
    w_h = 2.0 * math.pi * f_h
    sampled = discretise(resonator(w_h, 100.0, CUTOFF), PARAMS.ts, w_h, "prewarp")
    # the prewarp maps w_h exactly onto itself; 1e-4 Hz is far above the peak finder's resolution and far below
    # the resonator's -3 dB half-width (cutoff / 2 pi = 0.8 Hz)
    assert peak_frequency(sampled, f_h) == pytest.approx(f_h, abs=1e-4)
    assert abs(complex(sampled(complex(math.cos(w_h * PARAMS.ts), math.sin(w_h * PARAMS.ts))))) == pytest.approx(100.0)


@pytest.mark.parametrize("order", [1, 3, 5, 7])
def test_plain_tustin_displaces_the_peak(order):
    f_h = order * PARAMS.f0
    w_h = 2.0 * math.pi * f_h
    sampled = discretise(resonator(w_h, 100.0, CUTOFF), PARAMS.ts, w_h, "tustin")
    # Tustin's frequency warping: the continuous peak w_h appears at (2 / Ts) arctan(w_h Ts / 2)
    expected = math.atan(w_h * PARAMS.ts / 2.0) / (math.pi * PARAMS.ts)
    found = peak_frequency(sampled, f_h)
    assert found == pytest.approx(expected, abs=1e-4)
    print(f"h = {order}: prewarped peak {f_h:.4f} Hz, plain Tustin peak {found:.4f} Hz ({found - f_h:+.4f} Hz)")
    # the shift grows like h^3: 2 mHz at 60 Hz, 0.6 Hz at 420 Hz (most of the 0.8 Hz half-width)
    assert f_h - found > 1.7e-3 * order**3


def test_impulse_invariance_keeps_the_peak_close():
    w_h = 2.0 * math.pi * 7 * PARAMS.f0
    sampled = discretise(resonator(w_h, 100.0, CUTOFF), PARAMS.ts, w_h, "impulse")
    # poles map exactly (exp(s Ts)); the zero does not, which moves the peak by far less than plain Tustin's 0.6 Hz
    assert peak_frequency(sampled, 7 * PARAMS.f0) == pytest.approx(7 * PARAMS.f0, abs=0.05)


def test_biquad_is_the_section():
    w_h = 2.0 * math.pi * PARAMS.f0
    sampled = discretise(resonator(w_h, 50.0, CUTOFF), PARAMS.ts, w_h)
    b0, b1, b2, a1, a2 = biquad(sampled)
    z = complex(math.cos(0.3), math.sin(0.3))
    direct = (b0 + b1 / z + b2 / z**2) / (1 + a1 / z + a2 / z**2)
    assert direct == pytest.approx(complex(sampled(z)), rel=1e-12)


def test_bad_resonator_is_rejected():
    with pytest.raises(ValueError, match="cutoff > 0"):
        resonator(377.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="unknown discretisation"):
        discretise(resonator(377.0, 1.0, 5.0), PARAMS.ts, 377.0, "euler")
