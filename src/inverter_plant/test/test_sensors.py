"""The measurement chain against independent computations: the ADC's step and range, the seeded noise's statistics,
the anti-aliasing lag's response (the analog first-order filter's closed forms), gain and offset; the plant
publishes the readings and keeps its true state; the 12-bit profile is Table I plus sensors, the same inverter."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from gfvsi_common.config import shipped_config
from inverter_plant import load_parameters
from inverter_plant.identity import plant_digest
from inverter_plant.parameters import ParameterError, parameters_from_dict
from inverter_plant.plant_node import apply_plant_parameter
from inverter_plant.sensors import SENSED_SIGNALS, SensorChain, SensorSpec, SensorsSpec
from inverter_plant.simulator import InverterPlant

PARAMS = load_parameters()
TS = PARAMS.ts
PROFILE = shipped_config("inverter_plant", "system_sensors_12bit.yaml")


def _read(spec: SensorSpec, values: np.ndarray, seed: int = 0, signal: str = "i_inv") -> np.ndarray:
    chain = SensorChain(SensorsSpec(seed=seed, **{signal: spec}), TS)
    return np.array([chain.sense({signal: float(v)})[signal] for v in values])


def test_the_adc_reads_multiples_of_its_step_within_half_a_step_and_clips_at_its_range() -> None:
    spec = SensorSpec(bits=12, full_scale=100.0)
    q = 200.0 / 4096  # 48.8 mA: two full scales over 2^12 codes
    x = np.linspace(-120.0, 120.0, 20001)
    sensed = _read(spec, x)
    codes = sensed / q
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
    inside = (x > -100.0) & (x < 100.0 - q)
    assert np.max(np.abs(sensed[inside] - x[inside])) <= q / 2 * (1 + 1e-12)
    assert sensed.min() == pytest.approx(-100.0) and sensed.max() == pytest.approx(100.0 - q)
    assert len(np.unique(np.round(codes))) == 4096


def test_gain_error_and_offset_are_applied_as_written() -> None:
    x = np.linspace(-50.0, 50.0, 101)
    np.testing.assert_allclose(_read(SensorSpec(gain_error_pu=0.01, offset=0.2), x), 1.01 * x + 0.2, rtol=1e-15,
                               atol=1e-13)


def test_the_noise_is_the_seeded_white_gaussian_stream_with_its_rms() -> None:
    n, sigma = 20000, 0.049
    spec = SensorSpec(noise_rms=sigma)
    noise = _read(spec, np.zeros(n), seed=7)
    # the stream is numpy's for [seed, index of the signal]: i_inv is the first of SENSED_SIGNALS
    expected = sigma * np.random.default_rng([7, SENSED_SIGNALS.index("i_inv")]).standard_normal(n)
    np.testing.assert_allclose(noise, expected, rtol=1e-15)
    # its statistics: mean within 4 standard errors, RMS within 4 of its relative standard error 1/sqrt(2n)
    assert abs(noise.mean()) <= 4 * sigma / math.sqrt(n)
    assert abs(noise.std() / sigma - 1.0) <= 4 / math.sqrt(2 * n)
    # white: the lag-1 autocorrelation within 4/sqrt(n) of zero
    assert abs(np.corrcoef(noise[:-1], noise[1:])[0, 1]) <= 4 / math.sqrt(n)
    assert not np.array_equal(noise, _read(spec, np.zeros(n), seed=8))
    assert not np.array_equal(noise, _read(spec, np.zeros(n), seed=7, signal="v_pcc"))  # a stream per signal


def test_the_lag_is_the_analog_first_order_filter_at_the_samples() -> None:
    tau = 2.0e-4
    spec = SensorSpec(lag_s=tau)
    k = np.arange(400)
    t = k * TS
    # a ramp from rest (linear between samples, as the discretisation assumes): tau y' = t - y, y(0) = 0
    ramp = _read(spec, t)
    np.testing.assert_allclose(ramp, t - tau * (1.0 - np.exp(-t / tau)), atol=1e-15 + 1e-12 * t.max())
    # a step from 0 to 1 over the first period, then held: the ramp's response minus the same one period later
    step = _read(spec, np.minimum(t / TS, 1.0))
    late = np.maximum(t - TS, 0.0)
    expected = (t - tau * (1.0 - np.exp(-t / tau)) - (late - tau * (1.0 - np.exp(-late / tau)))) / TS
    np.testing.assert_allclose(step, expected, atol=1e-12)
    # a 60 Hz sine in steady state: gain 1/sqrt(1 + (w tau)^2), phase -atan(w tau), to (w ts)^2 / 12
    w = 2.0 * math.pi * PARAMS.f0
    n = 20000
    t = np.arange(n) * TS
    sine = _read(spec, np.sin(w * t))
    analog = np.sin(w * t - math.atan(w * tau)) / math.sqrt(1.0 + (w * tau) ** 2)
    settled = t > 10 * tau
    assert np.max(np.abs(sine[settled] - analog[settled])) <= (w * TS) ** 2 / 12


def test_a_sensor_needs_a_range_for_its_bits() -> None:
    with pytest.raises(ValueError, match="'bits' needs 'full_scale'"):
        SensorSpec(bits=12)


def test_the_plant_publishes_the_readings_and_keeps_its_true_state() -> None:
    sensed = InverterPlant(load_parameters(PROFILE), l_th=1e-4)
    exact = InverterPlant(PARAMS, l_th=1e-4)
    q = 200.0 / 4096
    for k in range(200):
        v = 300.0 * math.sin(2 * math.pi * PARAMS.f0 * k * TS)
        a, b = sensed.measure(), exact.measure()
        assert sensed.state == pytest.approx(exact.state, abs=1e-9)  # the same plant underneath
        assert (b.i_l, b.v_c, b.i_inv) == exact.state  # without sensors: exact
        assert round(a.i_inv / q) == pytest.approx(a.i_inv / q, abs=1e-9)  # a 12-bit reading
        assert (a.v_th, a.l_th, a.r_th) == (b.v_th, b.l_th, b.r_th)  # the truth, no sensor's
        sensed.advance(v)
        exact.advance(v)


def test_the_noise_scale_is_a_plant_parameter() -> None:
    plant = InverterPlant(load_parameters(PROFILE))
    assert apply_plant_parameter(plant, "sensor_noise_scale", 0.0) and plant.sensors.noise_scale == 0.0
    with pytest.raises(ParameterError, match="'sensor_noise_scale' must be a number >= 0"):
        apply_plant_parameter(plant, "sensor_noise_scale", -1.0)


def test_the_12bit_profile_is_table_i_with_sensors_and_the_same_inverter() -> None:
    profile = yaml.safe_load(PROFILE.read_text())
    table = yaml.safe_load(shipped_config("inverter_plant", "system.yaml").read_text())
    sensors = profile.pop("sensors")
    assert profile == table
    params = parameters_from_dict({**table, "sensors": sensors})
    assert plant_digest(params) == plant_digest(PARAMS)  # the sensors are not the inverter's identity
    assert params.sensors.i_inv is not None and params.sensors.i_inv.lsb == pytest.approx(200.0 / 4096)
    assert PARAMS.sensors == SensorsSpec() and not InverterPlant(PARAMS).sensors.active  # off by default
