"""Non-ideal resonant compensators and their discretisation at the control period.

A resonator at ``omega_h`` (rad/s) with peak gain ``gain`` (Ohm, V per A) and cut-off ``cutoff`` (rad/s) is

    R_h(s) = 2 gain cutoff s / (s^2 + 2 cutoff s + omega_h^2),

whose magnitude peaks at exactly ``omega_h`` with the value ``gain`` and falls by 3 dB at about
``omega_h +- cutoff`` (damping ratio ``cutoff / omega_h``). Plain Tustin maps the continuous frequency ``w`` to the
discrete ``(2 / Ts) arctan(w Ts / 2)``, which pulls the peak below ``omega_h``; Tustin prewarped at ``omega_h`` maps
``omega_h`` onto itself, so the peak stays put; impulse invariance keeps the poles at ``exp(s_pole Ts)``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np

if TYPE_CHECKING:
    import control

Method = Literal["prewarp", "tustin", "impulse"]
METHODS: tuple[Method, ...] = get_args(Method)


def resonator(omega_h: float, gain: float, cutoff: float) -> control.TransferFunction:
    """Continuous non-ideal resonator ``R_h(s)``.

    Parameters
    ----------
    omega_h : float
        Resonant frequency in rad/s (> 0).
    gain : float
        Peak gain ``|R_h(j omega_h)|`` in Ohm (>= 0).
    cutoff : float
        Cut-off ``omega_c`` in rad/s (> 0); the damping ratio is ``cutoff / omega_h``.
    """
    if not (omega_h > 0 and cutoff > 0 and gain >= 0):
        raise ValueError(f"resonator needs omega_h > 0, cutoff > 0, gain >= 0; got {omega_h}, {cutoff}, {gain}")
    import control  # here, not at the top: loading the gains (Method) must not cost control's ~1 s import

    return control.tf([2.0 * gain * cutoff, 0.0], [1.0, 2.0 * cutoff, omega_h**2])


def discretise(system: control.TransferFunction, ts: float, omega_h: float,
               method: str = "prewarp") -> control.TransferFunction:
    """Discretise a resonator at period ``ts`` (s).

    Parameters
    ----------
    system : control.TransferFunction
        Continuous resonator from :func:`resonator`.
    ts : float
        Sampling period in s.
    omega_h : float
        Its resonant frequency in rad/s (the prewarp frequency for ``method="prewarp"``).
    method : {"prewarp", "tustin", "impulse"}
        Tustin prewarped at ``omega_h``, plain Tustin, or impulse invariance (scaled by ``ts`` so the gain matches).

    Returns
    -------
    control.TransferFunction
        Discrete second-order section with sampling period ``ts``.
    """
    import control

    if method == "prewarp":
        return control.sample_system(system, ts, method="tustin", prewarp_frequency=omega_h)
    if method == "tustin":
        return control.sample_system(system, ts, method="tustin")
    if method == "impulse":
        # scipy's impulse invariance already scales by ts so that the discrete impulse response is ts * h(k ts)
        return control.sample_system(system, ts, method="impulse")
    raise ValueError(f"unknown discretisation method {method!r}; use one of {METHODS}")


def biquad(system: control.TransferFunction) -> tuple[float, float, float, float, float]:
    """Return ``(b0, b1, b2, a1, a2)`` of a discrete second-order section.

    The section is ``(b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)``.
    """
    num = np.asarray(system.num_list[0][0], dtype=float)
    den = np.asarray(system.den_list[0][0], dtype=float)
    if den.size != 3 or num.size > 3:
        raise ValueError(f"expected a second-order section, got num {num}, den {den}")
    num = np.concatenate([np.zeros(3 - num.size), num]) / den[0]
    a = den / den[0]
    return float(num[0]), float(num[1]), float(num[2]), float(a[1]), float(a[2])


def peak_frequency(system: control.LTI, f_guess: float, span: float = 0.05) -> float:
    """Frequency in Hz of the largest magnitude of ``system`` within ``f_guess * (1 +- span)``.

    Works for continuous and discrete systems; the search is a bounded scalar optimisation refined to 1e-9 Hz.
    """
    dt = system.dt if system.isdtime(strict=True) else None

    def negative_magnitude(f_hz: float) -> float:
        w = 2.0 * math.pi * f_hz
        point = np.exp(1j * w * dt) if dt else 1j * w
        return -abs(complex(np.squeeze(system(point))))

    low, high = f_guess * (1.0 - span), f_guess * (1.0 + span)
    # a coarse grid first: the peak is sharp and a bounded search alone could stop on a shoulder
    grid = np.linspace(low, high, 2001)
    best = grid[int(np.argmin([negative_magnitude(f) for f in grid]))]
    step = grid[1] - grid[0]
    from scipy.optimize import minimize_scalar  # here, not at the top: reading the gains must not load scipy

    result = minimize_scalar(negative_magnitude, bounds=(best - step, best + step), method="bounded",
                             options={"xatol": 1e-9})
    return float(result.x)
