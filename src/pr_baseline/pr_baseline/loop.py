"""The discrete current loop of the PR controller: loop gain, margins, closed-loop poles and damping.

The loop is :func:`inverter_plant.sampled_loop.closed_loop` of :func:`.controller.linear_law`: the exact ZOH
discretisation of the LCL + Thevenin grid plant at ``Ts`` with one sample of computation delay (a command computed
from the samples of step k is applied from step k+1), the PCC voltage feed-forward and the capacitor-current active
damping closed around it (both inner paths act on the same delayed command), and the PR feedback ``C(z)`` on the grid
current (or the inverter-side current, ``feedback: i_l``). Margins are those of the current loop broken at the error
``e``: ``L(z) = C(z) G_eff(z)`` with ``G_eff`` the delayed plant from the feedback command to the regulated current
with the inner paths closed. Margin conventions are python-control's: among all crossings, the phase margin of
smallest magnitude (``PM = (angle mod 360) - 180``, deg) and the gain margin of smallest ``|log GM|``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from inverter_plant import SystemParameters
from inverter_plant.sampled_loop import closed_loop, discrete_plant

from .controller import correction_gain, feedback_controller, linear_law
from .gains import HARMONICS, PRGains

_GRID_POINTS = 4000  # log-spaced points from 1 Hz to Nyquist; crossings are then refined by brentq


@dataclass(frozen=True)
class Margins:
    """Stability margins of a discrete SISO loop.

    Attributes
    ----------
    gm_db : float
        Gain margin in dB at the phase crossing nearest 0 dB (``inf`` if the phase never crosses -180 deg).
    pm_deg : float
        Phase margin in deg at the gain crossing with the smallest ``|PM|`` (``inf`` if ``|L|`` never crosses 1).
    f_gm, f_pm : float
        Frequencies of those crossings in Hz (``nan`` if none).
    gain_crossings, phase_crossings : tuple[tuple[float, float], ...]
        Every ``(f_Hz, PM_deg)`` and every ``(f_Hz, GM_dB)`` found.
    """

    gm_db: float
    pm_deg: float
    f_gm: float
    f_pm: float
    gain_crossings: tuple[tuple[float, float], ...]
    phase_crossings: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class LoopReport:
    """Analysis of the PR current loop at one grid impedance."""

    l_th: float
    r_th: float
    stable: bool
    spectral_radius: float
    damping: float
    loop_damping: float
    margins: Margins
    crossover_hz: float
    fundamental_tau_s: float

    def summary(self) -> str:
        """Return one line: L_Th, stability, pole radius, damping, PM and GM with their frequencies, crossover."""
        m = self.margins
        return (
            f"L_Th = {self.l_th * 1e3:5.2f} mH: {'stable  ' if self.stable else 'UNSTABLE'} "
            f"max|pole| = {self.spectral_radius:.5f}, "
            f"damping = {self.damping:+.3f} (loop modes {self.loop_damping:+.3f}), "
            f"PM = {m.pm_deg:6.1f} deg @ {m.f_pm:6.0f} Hz, GM = {m.gm_db:5.1f} dB @ {m.f_gm:6.0f} Hz, "
            f"crossover = {self.crossover_hz:6.0f} Hz, tau_1 = {self.fundamental_tau_s * 1e3:.1f} ms"
        )


def inner_plant(params: SystemParameters, gains: PRGains, l_th: float = 0.0, r_th: float = 0.0) -> control.StateSpace:
    """Return ``G_eff``: from the feedback command ``v_fb`` (the output of ``C(z)``) to the regulated current.

    The feed-forward and the active damping of :func:`.controller.linear_law` are closed around the delayed plant:
    ``v_inv = v_fb + ff * v_pcc - k_ad * (i_l - i_inv)``, static gains on the measurements. The regulated current
    is ``i_inv``, or with ``i_l`` feedback ``i_l - k_c (1 - z^-1) v_pcc`` (the capacitor-current correction enters
    the error with the opposite sign of the measurement).
    """
    plant = discrete_plant(params, l_th, r_th, delay=True)[:, "v_inv"]
    ff = 1.0 if gains.feedforward else 0.0
    static = {"v_pcc": ff, "i_l": -gains.active_damping, "i_inv": gains.active_damping}
    inner = [[static.get(name, 0.0) for name in plant.output_labels]]
    closed = control.feedback(plant, control.ss([], [], [], inner, params.ts), sign=1)
    column = {name: i for i, name in enumerate(plant.output_labels)}
    if gains.feedback == "i_inv":
        return closed[column["i_inv"], 0]
    k_c = correction_gain(gains, params.ts, params.c_f)
    pick = np.zeros((1, len(column)))
    pick[0, column["i_l"]], pick[0, column["v_pcc"]] = 1.0, -k_c
    previous = np.zeros((1, len(column)))
    previous[0, column["v_pcc"]] = 1.0
    # y = i_l - k_c v_pcc + k_c x_v with x_v[k+1] = v_pcc[k]
    measure = control.ss([[0.0]], previous, [[k_c]], pick, params.ts)
    return control.series(closed, measure)


def loop_gain(params: SystemParameters, gains: PRGains, l_th: float = 0.0, r_th: float = 0.0) -> control.StateSpace:
    """``L(z) = C(z) G_eff(z)``: the current loop broken at the error ``e``."""
    return control.series(inner_plant(params, gains, l_th, r_th), feedback_controller(gains, params.omega0, params.ts))


def _response(loop: control.StateSpace, f_hz: np.ndarray | float) -> np.ndarray:
    return np.asarray(loop(np.exp(2j * math.pi * np.asarray(f_hz) * loop.dt)))


def margins(loop: control.StateSpace) -> Margins:
    """Gain and phase margins of a discrete SISO loop, from its frequency response refined at each crossing."""
    nyquist = 0.5 / loop.dt
    f = np.geomspace(1.0, nyquist * (1.0 - 1e-9), _GRID_POINTS)
    r = _response(loop, f)
    mag = np.abs(r) - 1.0
    gains_found: list[tuple[float, float]] = []
    for i in np.nonzero(np.diff(np.sign(mag)))[0]:
        fc = brentq(lambda x: abs(complex(_response(loop, x))) - 1.0, f[i], f[i + 1], xtol=1e-9)
        pm = float(np.remainder(np.angle(complex(_response(loop, fc)), deg=True), 360.0) - 180.0)
        gains_found.append((float(fc), pm))
    phases_found: list[tuple[float, float]] = []
    arg = np.angle(-r)
    for i in np.nonzero(np.diff(np.sign(arg)))[0]:
        if abs(arg[i] - arg[i + 1]) > math.pi:  # a wrap of angle(-L) at +-180 deg is a crossing of 0 deg, not -180
            continue
        fp = brentq(lambda x: float(np.angle(-complex(_response(loop, x)))), f[i], f[i + 1], xtol=1e-9)
        value = complex(_response(loop, fp))
        if value.real < 0:
            phases_found.append((float(fp), float(-20.0 * math.log10(abs(value)))))
    pm_pick = min(gains_found, key=lambda c: abs(c[1]), default=(math.nan, math.inf))
    gm_pick = min(phases_found, key=lambda c: abs(c[1]), default=(math.nan, math.inf))
    return Margins(gm_pick[1], pm_pick[1], gm_pick[0], pm_pick[0], tuple(gains_found), tuple(phases_found))


def closed_loop_damping(poles: np.ndarray, ts: float, above_hz: float = 0.0) -> float:
    """Return the smallest damping ratio of discrete poles mapped by ``s = ln(z) / ts``; 1.0 if none is left.

    Only poles with a natural frequency above ``above_hz`` (Hz) count; poles at z = 0 (|z| <= 1e-12) are skipped.
    """
    z = np.asarray(poles, dtype=complex)
    z = z[np.abs(z) > 1e-12]
    s = np.log(z) / ts
    s = s[np.abs(s) > 2.0 * math.pi * above_hz]
    return float(np.min(-s.real / np.abs(s))) if s.size else 1.0


def fundamental_time_constant(poles: np.ndarray, ts: float, omega0: float) -> float:
    """Return the time constant (s) at which an error at ``omega0`` dies out: the slowest closed-loop pole near it.

    The poles within 30 % of ``omega0`` (rad/s) in natural frequency are the fundamental resonator's, moved by the
    loop; the slowest of them (the largest ``|z|``) sets how fast the current converges to a sinusoidal reference,
    ``tau = -ts / ln |z|``. ``nan`` if the loop has no pole there (no fundamental resonator).
    """
    z = np.asarray(poles, dtype=complex)
    z = z[np.abs(z) > 1e-12]
    s = np.log(z) / ts
    near = s[np.abs(np.abs(s) - omega0) < 0.3 * omega0]
    return float(-1.0 / np.max(near.real)) if near.size else math.nan


def analyse(params: SystemParameters, gains: PRGains, l_th: float = 0.0, r_th: float = 0.0) -> LoopReport:
    """Analyse the PR current loop at ``l_th`` (H), ``r_th`` (Ohm).

    Margins, closed-loop stability, damping and (lowest) crossover frequency.
    """
    loop = loop_gain(params, gains, l_th, r_th)
    poles = closed_loop(params, linear_law(gains, params.omega0, params.ts, params.c_f), l_th, r_th).poles()
    radius = float(np.max(np.abs(poles)))
    found = margins(loop)
    return LoopReport(
        l_th=l_th,
        r_th=r_th,
        stable=radius < 1.0,
        spectral_radius=radius,
        damping=closed_loop_damping(poles, params.ts),
        # the resonators' own poles are lightly damped by design (cut-off / h w0); the loop's modes lie above them
        loop_damping=closed_loop_damping(poles, params.ts, above_hz=1.5 * max(HARMONICS) * params.f0),
        margins=found,
        crossover_hz=min((f for f, _ in found.gain_crossings), default=math.nan),
        fundamental_tau_s=fundamental_time_constant(poles, params.ts, params.omega0),
    )
