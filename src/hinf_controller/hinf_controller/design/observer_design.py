"""The robust default controller: an observer-based current controller with an internal model.

It is tuned for the whole grid box (structured, fixed-order robust design).

Structure (inputs ``i_ref``, ``i_inv`` (A), ``v_pcc`` (V); output ``v_inv`` (V)):

- a one-step **predictor** of the LCL filter's own states ``[i_l, v_c, i_inv]``. Its model has ``v_inv`` and the
  *measured* ``v_pcc`` as inputs and ``i_inv`` as output, so it holds no grid impedance at all: it is exact for
  every ``L_Th``, ``R_Th`` (up to holding ``v_pcc`` over a period). It predicts the state at ``t_{k+1}``, when the
  command computed now takes effect, which removes the computation delay from the damping path;
- **virtual active damping** from the predicted capacitor current ``i_C = i_l - i_inv`` (no capacitor sensor),
  plus feedback of the predicted ``v_c`` and ``i_inv``;
- an undamped **internal model** of the fundamental (resonator with infinite gain at w0: zero steady-state error
  and zero emf leak at w0), damped resonators at 3, 5, 7 w0 with phase lead, a proportional error gain;
- a **band-pass PCC feed-forward** (zero phase at w0 and at 3, 5, 7 w0, second-order sections): it rejects sags
  and grid-voltage harmonics without the broadband positive feedback through the grid impedance that makes a
  plain v_pcc feed-forward unstable on weak grids.

The gains are tuned by :func:`tune` (Nelder-Mead on a smooth cost): linear time-domain tracking error after a
reference step and after a grid-voltage step at the box's stiff and weak ends, subject to the worst-case peak input
sensitivity ``max_{L_Th, R_Th} ||S_i||_inf`` staying below a bound over the box (a penalty), i.e. a
fixed-structure robust design in the sense of structured H-infinity (Apkarian & Noll), with the H-infinity
constraint on ``S_i`` over the box. The design file records the gains, so :func:`build_design` rebuilds it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import control
import numpy as np
import scipy.linalg
import scipy.optimize

from inverter_plant import SystemParameters
from inverter_plant.sampled_loop import (
    LOOP_INPUTS,
    LOOP_OUTPUTS,
    closed_loop,
    discrete_plant,
    input_sensitivity,
    pole_radius,
)

from ..design_file import Design

__all__ = ["HARMONICS", "ObserverGains", "box_damping", "box_si_peak", "build_design", "design_figures",
           "harmonic_error", "jump_errors", "modal_damping", "step_errors", "tune"]

HARMONICS = (1, 3, 5, 7)
INPUTS = ("i_ref", "i_inv", "v_pcc")


@dataclass(frozen=True)
class ObserverGains:
    """Gains of the observer-based controller, SI units.

    Attributes
    ----------
    kp : float
        Proportional gain on the error, Ohm.
    k_ad : float
        Virtual active damping on the predicted capacitor current, Ohm.
    k_vc : float
        Feedback of the predicted capacitor voltage, V/V.
    k_ig : float
        Feedback of the predicted grid current, Ohm.
    g_ff : float
        Direct PCC voltage feed-forward, V/V.
    g_bp : float
        Band-pass PCC feed-forward gain at w0, V/V.
    zeta_bp : float
        Damping of the band-pass (its half-power bandwidth is 2 zeta_bp w0).
    g_bp3, g_bp5, g_bp7 : float
        Band-pass PCC feed-forward gains at 3, 5, 7 w0, V/V (zero phase there, damping ``zeta_bph``).
    zeta_bph : float
        Damping of the harmonic band-pass sections.
    k_r1 : float
        Gain of the undamped fundamental resonator ``k_r1 s / (s^2 + w0^2)``, Ohm rad/s.
    k_r3, k_r5, k_r7 : float
        Peak gains (Ohm) of the damped harmonic resonators.
    phi_r3, phi_r5, phi_r7 : float
        Phase lead of the harmonic resonators, rad.
    zeta_h : float
        Damping of the harmonic resonators.
    observer_q : float
        Process-to-measurement noise ratio of the predictor's Kalman gain (A^2 / A^2 per state).
    l_ff : float
        Reference feed-forward inductance, H: ``v_inv += l_ff (i_ref[k] - i_ref[k-1]) / Ts``, the voltage the
        filter inductors need for the reference's own rate of change, so that a set-point step does not wait for
        the resonator to build it up. It reads ``i_ref`` alone (the second degree of freedom): the feedback from
        ``i_inv`` and ``v_pcc``, hence S_i and the closed-loop poles, do not depend on it. 0 (the default) leaves
        it out, with its state.
    tau_ff : float
        Time constant (s) of a first-order low-pass on that feed-forward: ``v_ff[k] = a v_ff[k-1] + (1 - a) l_ff
        (i_ref[k] - i_ref[k-1]) / Ts``, ``a = exp(-Ts / tau_ff)``. A set-point jump then asks for the volts over a
        few samples instead of one, which kicks the LCL resonance less (its ringing after a load step is what fails
        IEEE 519's even-order limits near it). Outside the loop too; 0 (the default) leaves it out, with its
        state.
    ff_taps : tuple of float
        Shape of that feed-forward over M samples (an FIR on the reference's differences):
        ``v_ff[k] = l_ff / Ts sum_m ff_taps[m] (i_ref[k-m] - i_ref[k-m-1])``, M - 1 more states (the reference's
        delay line). Taps that sum to 1 keep ``l_ff``'s low-frequency inductance; spread over half a period of
        the LCL resonance they move the current without ringing it (:func:`.feedforward.shaped_taps`). Empty (the
        default) is the single tap ``(1.0,)``. Not with ``tau_ff``.
    """

    kp: float
    k_ad: float
    k_vc: float
    k_ig: float
    g_ff: float
    g_bp: float
    zeta_bp: float
    g_bp3: float
    g_bp5: float
    g_bp7: float
    zeta_bph: float
    k_r1: float
    k_r3: float
    k_r5: float
    k_r7: float
    phi_r3: float
    phi_r5: float
    phi_r7: float
    zeta_h: float
    observer_q: float
    l_ff: float = 0.0
    tau_ff: float = 0.0
    ff_taps: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        """Hold ``ff_taps`` as a tuple of floats (a YAML or JSON list stays hashable and comparable)."""
        object.__setattr__(self, "ff_taps", tuple(float(w) for w in self.ff_taps))
        if self.ff_taps and self.tau_ff != 0.0:
            raise ValueError("ff_taps and tau_ff both shape the reference feed-forward: give one of them")


def filter_model(params: SystemParameters) -> control.StateSpace:
    """Return the predictor's model: the LCL filter alone, ZOH-sampled at ``params.ts``, driven by the PCC voltage.

    ``L_g di_inv/dt = v_c - v_pcc - R_g i_inv``: with the PCC voltage as an input no grid impedance appears. That is
    the plant on a stiff grid (``L_Th = R_Th = 0``, where ``v_pcc = v_th``), so the model is
    :func:`inverter_plant.sampled_loop.discrete_plant` there, its ``v_th`` input read as ``v_pcc``.

    Returns
    -------
    control.StateSpace
        States ``i_l, v_c, i_inv`` (A, V, A); inputs ``v_inv``, ``v_pcc`` (V); output ``i_inv`` (A).
    """
    return control.ss(discrete_plant(params, 0.0, 0.0, outputs=("i_inv",)), inputs=["v_inv", "v_pcc"])


def _resonator(omega: float, gain: float, zeta: float, phase: float, ts: float) -> control.StateSpace:
    """``g (s cos phase - omega sin phase) / (s^2 + 2 zeta omega s + omega^2)``, prewarped Tustin at ``omega``.

    ``g = gain`` when ``zeta = 0`` (undamped, Ohm rad/s), else ``2 zeta omega gain`` (peak ``gain`` Ohm).
    """
    g = gain if zeta == 0.0 else 2.0 * zeta * omega * gain
    return _second_order(g * math.cos(phase), -g * omega * math.sin(phase), zeta, omega, ts)


def _second_order(b1: float, b0: float, zeta: float, omega: float, ts: float) -> control.StateSpace:
    """``(b1 s + b0) / (s^2 + 2 zeta omega s + omega^2)`` in controllable form, prewarped Tustin at ``omega``.

    Built as a state-space system so that a zero gain keeps its two (then unused) states: the layout of the design
    does not depend on the gains' values.
    """
    continuous = control.ss([[0.0, 1.0], [-omega**2, -2.0 * zeta * omega]], [[0.0], [1.0]], [[b0, b1]], [[0.0]])
    return control.sample_system(continuous, ts, method="tustin", prewarp_frequency=omega)


def _band_pass(omega: float, gain: float, zeta: float, ts: float) -> control.StateSpace:
    """Return the band-pass ``gain 2 zeta omega s / (s^2 + 2 zeta omega s + omega^2)``, prewarped Tustin at ``omega``.

    Its gain at ``omega`` is ``gain``, its phase there zero.
    """
    return _second_order(2.0 * zeta * omega * gain, 0.0, zeta, omega, ts)


def build_design(params: SystemParameters, gains: ObserverGains, provenance: dict[str, Any] | None = None) -> Design:
    """Build the discrete controller of ``gains`` as a :class:`Design` with inputs ``[i_ref, i_inv, v_pcc]``.

    States ``[x_hat (i_l, v_c, i_inv), v_applied, resonators (2 each), band-passes (2 each; a harmonic one with
    gain 0 is left out), i_ref[k-1] (only if l_ff != 0), v_ff[k-1] (only if l_ff and tau_ff != 0) or
    i_ref[k-2] .. i_ref[k-M] (M ff_taps)]``. The design's
    ``antiwindup`` column feeds the applied (saturated) command to the predictor, and conditions the resonators
    with the realisable error (Hanus) so that saturation winds nothing up; the reference delay (and the
    feed-forward's low-pass) is not conditioned (it holds the raw previous reference, so the feed-forward asks for
    the reference's own slope, not for a catch-up after a saturated step), nor is its delay line.
    """
    ts, w0 = params.ts, params.omega0
    model = filter_model(params)
    phi, gam, c_obs = np.asarray(model.A), np.asarray(model.B), np.asarray(model.C)
    q = gains.observer_q * np.eye(3)
    p = scipy.linalg.solve_discrete_are(phi.T, c_obs.T, q, np.eye(1))
    l_obs = phi @ p @ c_obs.T @ np.linalg.inv(c_obs @ p @ c_obs.T + np.eye(1))  # predictor gain
    sections = [_resonator(w0, gains.k_r1, 0.0, 0.0, ts)] + [
        _resonator(h * w0, getattr(gains, f"k_r{h}"), gains.zeta_h, getattr(gains, f"phi_r{h}"), ts)
        for h in HARMONICS[1:]
    ]
    # a harmonic band-pass with a gain of exactly 0 is left out (two states less per section on every step)
    band_passes = [_band_pass(h * w0, gain, zeta, ts) for h, gain, zeta in (
        (1, gains.g_bp, gains.zeta_bp), (3, gains.g_bp3, gains.zeta_bph), (5, gains.g_bp5, gains.zeta_bph),
        (7, gains.g_bp7, gains.zeta_bph)) if h == 1 or gain != 0.0]
    filtered = gains.l_ff != 0.0 and gains.tau_ff != 0.0
    taps = gains.ff_taps if gains.l_ff != 0.0 else ()
    n = 4 + 2 * len(sections) + 2 * len(band_passes) + (gains.l_ff != 0.0) + filtered + max(len(taps) - 1, 0)
    a, b, c, d = np.zeros((n, n)), np.zeros((n, 3)), np.zeros((1, n)), np.zeros((1, 3))
    # predictor: x_hat+ = phi x_hat + gam_v v_applied + gam_p v_pcc + L (i_inv - c x_hat)
    a[:3, :3], a[:3, 3] = phi - l_obs @ c_obs, gam[:, 0]
    b[:3, 1], b[:3, 2] = l_obs[:, 0], gam[:, 1]
    # state feedback on the prediction x_hat+ (an affine function of the state and inputs of this step)
    k_state = np.array([-gains.k_ad, -gains.k_vc, gains.k_ad - gains.k_ig])
    c[0, :4] = k_state @ a[:3, :4]
    d[0] = k_state @ b[:3]
    d[0, :2] += (gains.kp, -gains.kp)
    d[0, 2] += gains.g_ff
    i = 4
    feedthrough_e = gains.kp
    antiwindup = np.zeros((n, 1))
    for section in sections:
        s_a, s_b, s_c, s_d = (np.asarray(m, dtype=float) for m in (section.A, section.B, section.C, section.D))
        a[i:i + 2, i:i + 2] = s_a
        b[i:i + 2, 0], b[i:i + 2, 1] = s_b[:, 0], -s_b[:, 0]
        c[0, i:i + 2] = s_c[0]
        d[0, :2] += (s_d[0, 0], -s_d[0, 0])
        feedthrough_e += s_d[0, 0]
        i += 2
    for section in band_passes:
        a[i:i + 2, i:i + 2] = section.A
        b[i:i + 2, 2] = np.asarray(section.B)[:, 0]
        c[0, i:i + 2] = np.asarray(section.C)[0]
        d[0, 2] += float(section.D[0, 0])
        i += 2
    if gains.l_ff != 0.0:  # reference feed-forward l_ff (i_ref[k] - i_ref[k-1]) / ts; state i is i_ref[k-1]
        b[i, 0] = 1.0
        pole = math.exp(-ts / gains.tau_ff) if filtered else 0.0
        gain = (1.0 - pole) * gains.l_ff / ts
        c[0, i] = -gain
        d[0, 0] += gain
        if filtered:  # low-passed: state i + 1 is v_ff[k-1]
            a[i + 1, i + 1], a[i + 1, i], b[i + 1, 0] = pole, -gain, gain
            c[0, i + 1] = pole
        if taps:  # shaped: states i .. i + M - 1 are r[k-1] .. r[k-M], h[j] the coefficient of r[k-j]
            h = np.diff(np.concatenate([[0.0], taps, [0.0]]))
            d[0, 0] += gain * (h[0] - 1.0)
            c[0, i:i + len(taps)] = gain * h[1:]
            for j in range(1, len(taps)):
                a[i + j, i + j - 1] = 1.0
    # the applied command of this step is the next state of "v_applied"
    a[3], b[3] = c[0], d[0]
    antiwindup[3, 0] = 1.0
    for j in range(len(sections)):
        rows = slice(4 + 2 * j, 6 + 2 * j)
        antiwindup[rows, 0] = b[rows, 0] / feedthrough_e
    system = control.ss(a, b, c, d, ts, inputs=list(INPUTS), outputs="v_inv")
    # tau_ff and ff_taps at their defaults are left out of the record: older files are rebuilt as they were
    recorded = {k: list(v) if k == "ff_taps" else v for k, v in asdict(gains).items()
                if (k, v) not in (("tau_ff", 0.0), ("ff_taps", ()))}
    record = {"structure": "observer_internal_model", "gains": recorded} | dict(provenance or {})
    return Design.from_statespace(system, record, inputs=INPUTS, antiwindup=antiwindup)


def tuning_grid(params: SystemParameters) -> np.ndarray:
    """Return a coarse S_i grid for the search (Hz): 300 log-spaced points and 41 around each harmonic up to the 7th.

    The shipped design is verified on the full :func:`inverter_plant.sampled_loop.frequency_grid`.
    """
    bands = [np.linspace(0.8 * h * params.f0, 1.2 * h * params.f0, 41) for h in range(1, 8)]
    return np.unique(np.concatenate([np.logspace(0.0, math.log10(0.4999 / params.ts), 300), *bands]))


def box_si_peak(params: SystemParameters, design: Design, l_th: Sequence[float],
                r_th: Sequence[float], f_hz: np.ndarray | None = None) -> tuple[float, float]:
    """``(worst peak |S_i|, worst pole radius)`` over the grid ``l_th x r_th``; the peak is inf if any is unstable.

    ``f_hz``: the frequency grid (default :func:`inverter_plant.sampled_loop.frequency_grid`).
    """
    system = design.to_statespace()
    worst, radius = 0.0, 0.0
    for l_value in l_th:
        for r_value in r_th:
            radius = max(radius, pole_radius(params, system, l_value, r_value))
            if radius >= 1.0:
                return math.inf, radius
            worst = max(worst, float(np.max(np.abs(input_sensitivity(params, system, l_value, r_value, f_hz)[1]))))
    return worst, radius


def modal_damping(params: SystemParameters, design: Design, l_th: float, r_th: float = 0.0,
                  band: float = 0.15) -> tuple[float, float]:
    """``(damping ratio, frequency in Hz)`` of the least damped closed-loop mode that is not a resonator's own.

    The modes are ``s = log(z) / Ts`` of the eigenvalues ``z`` of :func:`inverter_plant.sampled_loop.closed_loop`;
    a mode within ``band`` (relative) of ``h f0`` for ``h`` in :data:`HARMONICS` belongs to the internal model or
    the harmonic resonators (lightly damped by design) and is left out. What remains is, in practice, the LCL
    resonance as the loop leaves it (a step excites it: it rings at its own frequency, between the harmonics).
    """
    z = np.linalg.eigvals(np.asarray(closed_loop(params, design.to_statespace(), l_th, r_th).A)).astype(complex)
    z = z[(np.abs(z) > 1e-12) & (z.imag >= 0.0)]
    s = np.log(z) / params.ts
    f_hz = s.imag / (2.0 * math.pi)
    zeta = -s.real / np.abs(s)
    own = np.zeros(s.size, dtype=bool)
    for h in HARMONICS:
        own |= np.abs(f_hz - h * params.f0) <= band * h * params.f0
    if own.all():
        return 1.0, 0.0
    index = int(np.argmin(np.where(own, np.inf, zeta)))
    return float(zeta[index]), float(f_hz[index])


def box_damping(params: SystemParameters, design: Design, l_th: Sequence[float],
                r_th: Sequence[float]) -> tuple[float, float, float]:
    """``(damping ratio, Hz, L_Th)`` of the least damped non-resonator mode (:func:`modal_damping`) over the grid."""
    worst = (math.inf, 0.0, 0.0)
    for l_value in l_th:
        for r_value in r_th:
            zeta, f_hz = modal_damping(params, design, l_value, r_value)
            if zeta < worst[0]:
                worst = (zeta, f_hz, float(l_value))
    return worst


def _transient(a: np.ndarray, x0: np.ndarray, out: np.ndarray, n_steps: int, *,
               iterate: bool | None = None) -> np.ndarray:
    """``out A^k x0`` for ``k = 0 .. n_steps - 1`` and every column of ``x0`` (n x m): shape (m, n_steps).

    One eigendecomposition for all columns, or ``n_steps`` products: those when ``iterate`` is True, or (None) when
    ``A`` is defective (its eigenvectors nearly dependent: a chain of delays, as a shaped feed-forward's, is a
    Jordan block at 0) and the modal sum would be wrong.
    """
    lam, vec = np.linalg.eig(a)
    if iterate is None:
        iterate = np.linalg.cond(vec) > 1e8
    if iterate:
        x, values = np.asarray(x0, dtype=complex), np.empty((x0.shape[1], n_steps), dtype=complex)
        for step in range(n_steps):
            values[:, step] = out @ x
            x = a @ x
        return values
    coefficients = np.linalg.solve(vec, x0)  # (n, m)
    modal: np.ndarray = ((out @ vec)[:, None] * coefficients).T @ (lam[:, None] ** np.arange(n_steps)[None, :])
    return modal


#: How long the step and jump errors are measured, in cycles of f0: 5.4 cycles (90 ms at 60 Hz), the window the
#: analysis gives a set-point or grid event in the shipped scenarios; the jump's tail is its last two cycles.
ERROR_CYCLES, TAIL_CYCLES = 5.4, 2.0


def step_errors(params: SystemParameters, design: Design, l_th: float, r_th: float = 0.0,
                duration_cycles: float = ERROR_CYCLES, ref_step_pu: float = 0.5,
                sag_pu: float = 0.2) -> tuple[float, float]:
    """RMS tracking error (% of rated RMS) of the linear loop after a reference and a grid-voltage step.

    From steady state: ``i_ref`` gains ``ref_step_pu`` of the rated peak (a sinusoid at w0), or the grid emf loses
    ``sag_pu`` of its nominal peak; the error over ``duration_cycles`` cycles of f0. Computed in closed form: the
    steady-state sinusoid plus the transient ``A_cl^k (x_0 - x_ss)`` (:func:`_transient`).
    """
    loop = closed_loop(params, design.to_statespace(), l_th, r_th)
    a_cl, error_row = np.asarray(loop.A), LOOP_OUTPUTS.index("e")
    out = loop.C[error_row]
    n_steps = round(duration_cycles / (params.f0 * params.ts))
    k = np.arange(n_steps)
    z = np.exp(1j * params.omega0 * params.ts)
    steps = (("i_ref", ref_step_pu * params.i_rated_peak), ("v_th", -sag_pu * params.v_rms * math.sqrt(2.0)))
    columns = [LOOP_INPUTS.index(name) for name, _ in steps]
    phasors = np.array([amplitude * np.exp(0.3j) / 1j for _, amplitude in steps])  # u_k = amplitude sin(w0 k ts + 0.3)
    x_ss = np.linalg.solve(z * np.eye(a_cl.shape[0]) - a_cl, loop.B[:, columns]) * phasors  # (n, 2)
    steady = (out @ x_ss + loop.D[error_row, columns] * phasors)[:, None] * z**k[None, :]
    errors = np.real(steady + _transient(a_cl, -x_ss, out, n_steps))
    reference, sag = 100.0 * np.sqrt(np.mean(errors**2, axis=1)) / params.i_rated_rms
    return float(reference), float(sag)


def jump_errors(params: SystemParameters, design: Design, l_th_from: float, l_th_to: float,
                duration_cycles: float = ERROR_CYCLES, tail_cycles: float = TAIL_CYCLES,
                phases: Sequence[float] = (0.0, math.pi / 2.0)) -> tuple[float, float]:
    """RMS tracking error and tail (% of rated RMS) of the linear loop after the grid inductance jumps.

    At rated current (power factor ``params.pf``) and nominal emf the loop is in steady state on ``l_th_from`` (H);
    at a phase ``phi`` of the emf (rad, each of ``phases``) the grid becomes ``l_th_to``: the plant's states (the
    currents and the capacitor voltage) carry over, the loop answers with its matrices on the new grid. The
    reference and the emf stay sinusoids (no PLL), as in :func:`step_errors`. Returns the largest error over
    ``duration_cycles`` cycles of f0 and the largest over its last ``tail_cycles``, each over the phases (possibly
    from different ones): how fast and how completely the feedback absorbs case4's L_Th jump (the tuning jumps
    between the ends of its ``l_th_perf_h``).
    """
    controller = design.to_statespace()
    loops = [closed_loop(params, controller, l_value) for l_value in (l_th_from, l_th_to)]
    a_to = np.asarray(loops[1].A)
    out = loops[1].C[LOOP_OUTPUTS.index("e")]
    d_e = loops[1].D[LOOP_OUTPUTS.index("e"), :2]
    cycle = 1.0 / (params.f0 * params.ts)  # samples per cycle of f0
    n_steps, n_tail = round(duration_cycles * cycle), round(tail_cycles * cycle)
    z = np.exp(1j * params.omega0 * params.ts)
    k = np.arange(n_steps)
    lag = math.acos(params.pf)
    worst = (0.0, 0.0)
    for phase in phases:  # u_k = amplitude sin(w0 k ts + angle) as phasors (columns i_ref, v_th of LOOP_INPUTS)
        u = np.array([params.i_rated_peak * np.exp(1j * (phase - lag)), params.v_rms * math.sqrt(2.0)
                      * np.exp(1j * phase)]) / 1j
        x_ss = [np.linalg.solve(z * np.eye(a.shape[0]) - a, loop.B[:, :2] @ u)
                for loop, a in zip(loops, (np.asarray(loops[0].A), a_to), strict=True)]
        steady = (out @ x_ss[1] + d_e @ u) * z**k
        error = np.real(steady + _transient(a_to, (x_ss[0] - x_ss[1])[:, None], out, n_steps)[0])
        rms = 100.0 * float(np.sqrt(np.mean(error**2))) / params.i_rated_rms
        tail = 100.0 * float(np.sqrt(np.mean(error[-n_tail:] ** 2))) / params.i_rated_rms
        worst = (max(worst[0], rms), max(worst[1], tail))
    return worst


def harmonic_error(params: SystemParameters, design: Design, l_th: float, harmonics_pu: dict[int, float],
                   r_th: float = 0.0) -> float:
    """Return the steady RMS grid-current distortion (% of rated RMS) from grid-emf harmonics.

    ``harmonics_pu`` is ``{h: amplitude / fundamental}``; the distortion is
    ``sqrt(sum_h |Y(j h w0)|^2 (a_h V_peak)^2 / 2)`` with ``Y`` the loop's emf-to-current admittance.
    """
    loop = closed_loop(params, design.to_statespace(), l_th, r_th)
    a_cl, b_th = np.asarray(loop.A), loop.B[:, LOOP_INPUTS.index("v_th")]
    out = loop.C[LOOP_OUTPUTS.index("i_inv")]
    v_peak = params.v_rms * math.sqrt(2.0)
    total = 0.0
    for h, amplitude in harmonics_pu.items():
        z = np.exp(1j * h * params.omega0 * params.ts)
        admittance = out @ np.linalg.solve(z * np.eye(a_cl.shape[0]) - a_cl, b_th)
        total += (abs(admittance) * amplitude * v_peak) ** 2 / 2.0
    return 100.0 * math.sqrt(total) / params.i_rated_rms


def tune(params: SystemParameters, start: ObserverGains, *, si_bound: float, l_th_box: Sequence[float],
         r_th_box: Sequence[float], l_th_perf: Sequence[float], harmonics_pu: dict[int, float] | None = None,
         restarts: int = 3, evaluations: int = 1500, seed: int = 1, sag_weight: float = 1.0,
         zeta_floor: float = 0.0, si_weight: float = 30.0, jump_weight: float = 0.0, jump_tail_weight: float = 0.0,
         progress: Callable[[str], None] = print) -> tuple[ObserverGains, dict[str, Any]]:
    """Minimise the summed step errors and harmonic distortion at ``l_th_perf``, subject to |S_i| <= ``si_bound``.

    The distortion is :func:`harmonic_error` for ``harmonics_pu``; the bound holds for the worst |S_i| on the box.
    Each sag error counts ``sag_weight`` times (the reference step once): with a reference feed-forward
    (``l_ff``) the reference path no longer needs the feedback, which can then be spent on grid disturbances.
    A harmonic band-pass gain (``g_bp3``, ``g_bp5``, ``g_bp7``) or ``l_ff`` that starts at 0 stays 0: its states
    are left out of the design, and the search does not bring them back for a negligible gain. ``tau_ff`` and
    ``ff_taps`` are not searched (the step errors, blind to the ringing they avoid, would only undo them).

    The bound is a penalty ``si_weight (max|S_i| - si_bound)_+`` (an unstable point costs 100 + 1000 (radius - 1)):
    once the error terms outweigh its slope, lowering ``si_bound`` alone no longer moves the optimum.
    ``zeta_floor`` > 0 adds ``300 (zeta_floor - zeta_min)_+``, ``zeta_min`` the damping ratio of the least damped
    non-resonator closed-loop mode over the box (:func:`box_damping`): a step excites the LCL resonance the loop
    leaves, and a lightly damped one rings long enough to fail the IEEE 519 limit at its (even) harmonic order.
    ``jump_weight`` and ``jump_tail_weight`` > 0 add that many times :func:`jump_errors`' error and tail (the grid
    inductance jumping from the first ``l_th_perf`` to the last, case4's event).
    Nelder-Mead in log coordinates for positive gains; ``restarts`` perturbed restarts from the best point.

    Returns
    -------
    gains : ObserverGains
    figures : dict
        ``si_peak``, ``pole_radius`` and the step errors at each ``l_th_perf``.
    """
    names = [f.name for f in fields(ObserverGains)]
    positive = {"kp", "zeta_bp", "zeta_bph", "k_r1", "k_r3", "k_r5", "k_r7", "observer_q", "zeta_h", "l_ff"}
    fixed = {"zeta_h", "tau_ff", "ff_taps"} | {
        name for name in ("g_bp3", "g_bp5", "g_bp7", "l_ff") if getattr(start, name) == 0.0}
    free = [name for name in names if name not in fixed]
    grid = tuning_grid(params)

    def gains_of(x: np.ndarray) -> ObserverGains:
        values: dict[str, Any] = {name: float(10.0**v if name in positive else v)
                                  for name, v in zip(free, x, strict=True)}
        return replace(start, **values)

    def cost(x: np.ndarray) -> float:
        try:
            design = build_design(params, gains_of(x))
        except (ValueError, np.linalg.LinAlgError):
            return 1e3
        peak, radius = box_si_peak(params, design, l_th_box, r_th_box, grid)
        if not math.isfinite(peak):
            return 100.0 + 1000.0 * (radius - 1.0)
        errors = [reference + sag_weight * sag
                  for reference, sag in (step_errors(params, design, l_value) for l_value in l_th_perf)]
        distortion = [harmonic_error(params, design, l_value, harmonics) for l_value in l_th_perf]
        damping = 0.0
        if zeta_floor > 0.0:
            damping = 300.0 * max(0.0, zeta_floor - box_damping(params, design, l_th_box, r_th_box)[0])
        jump = 0.0
        if jump_weight > 0.0 or jump_tail_weight > 0.0:
            rms, tail = jump_errors(params, design, l_th_perf[0], l_th_perf[-1])
            jump = jump_weight * rms + jump_tail_weight * tail
        return sum(errors) + sum(distortion) + si_weight * max(0.0, peak - si_bound) + damping + jump

    harmonics = dict(harmonics_pu or {})
    x0 = np.array([math.log10(getattr(start, n)) if n in positive else getattr(start, n) for n in free])
    rng = np.random.default_rng(seed)
    best = scipy.optimize.minimize(cost, x0, method="Nelder-Mead",
                                   options={"maxfev": evaluations, "xatol": 1e-4, "fatol": 1e-4, "adaptive": True})
    progress(f"tune: start {cost(x0):.3f} -> {best.fun:.3f}; gains {asdict(gains_of(best.x))}")
    for attempt in range(restarts):
        trial = scipy.optimize.minimize(cost, best.x + rng.normal(0.0, 0.1, best.x.size), method="Nelder-Mead",
                                        options={"maxfev": evaluations, "xatol": 1e-4, "fatol": 1e-4,
                                                 "adaptive": True})
        progress(f"tune: restart {attempt + 1}/{restarts}: {trial.fun:.3f} (best {min(best.fun, trial.fun):.3f})")
        if trial.fun < best.fun:
            best = trial
        progress(f"tune: best gains so far {asdict(gains_of(best.x))}")
    gains = gains_of(best.x)
    figures = design_figures(params, build_design(params, gains), l_th_box, r_th_box, l_th_perf, harmonics)
    return gains, figures | {"cost": float(best.fun)}


def design_figures(params: SystemParameters, design: Design, l_th_box: Sequence[float], r_th_box: Sequence[float],
                   l_th_perf: Sequence[float], harmonics_pu: dict[int, float]) -> dict[str, Any]:
    """Evaluate what the tuning weighs, on the full S_i grid.

    The worst peak |S_i| and pole radius over the box, the step errors (reference, sag) and the harmonic distortion
    (% of rated RMS) at each ``l_th_perf``, and :func:`jump_errors` from the first ``l_th_perf`` to the last.
    """
    peak, radius = box_si_peak(params, design, l_th_box, r_th_box)
    return {"si_peak": float(peak), "pole_radius": float(radius),
            "jump_error_pct": list(jump_errors(params, design, l_th_perf[0], l_th_perf[-1])),
            "step_errors_pct": {f"{l_value:g}": [float(e) for e in step_errors(params, design, l_value)]
                                for l_value in l_th_perf},
            "harmonic_error_pct": {f"{l_value:g}": harmonic_error(params, design, l_value, harmonics_pu)
                                   for l_value in l_th_perf}}
