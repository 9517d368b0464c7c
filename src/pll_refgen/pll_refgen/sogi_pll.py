"""Single-phase SOGI-SRF-PLL: frequency-adaptive SOGI quadrature generator + synchronous-frame PLL.

Signal flow per sample (paper Fig. 1, "PLL" block)::

    v_pcc --> SOGI-QSG(k, w) --> (v_alpha, v_beta) --> Park(theta) --> v_q / |v| --> PI --> w --> sum --> theta
                   ^                                                                      |
                   +----------------------------- w (previous sample) <-------------------+

Continuous SOGI (``D(s) = v_alpha/v = k w s / (s^2 + k w s + w^2)``, ``Q(s) = v_beta/v = k w^2 / (s^2 + k w s + w^2)``):
for ``v = V sqrt(2) sin(theta)`` it gives ``v_alpha = V sqrt(2) sin(theta)`` and ``v_beta = -V sqrt(2) cos(theta)``.
The Park projection on the estimated phase ``theta_hat`` then gives
``v_q = v_alpha cos(theta_hat) + v_beta sin(theta_hat) = V sqrt(2) sin(theta - theta_hat)``, the phase detector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import PllSettings

TWO_PI = 2.0 * math.pi
_DEFAULT = PllSettings()  # the constructor's defaults: those of config/pll.yaml

# The linear design treats the SOGI envelope as instantaneous; its decay rate k*w0/2 must exceed the PLL's
# decay rate zeta*wn = 4/t_s by at least this factor, or the two loops interact and the lock overshoots.
MIN_BANDWIDTH_SEPARATION = 2.0


@dataclass(frozen=True)
class PllGains:
    """PI loop-filter gains of the SRF-PLL (error in rad, output in rad/s).

    Attributes
    ----------
    kp : float
        Proportional gain in 1/s.
    ki : float
        Integral gain in 1/s^2.
    omega_n : float
        Natural angular frequency of the linearised loop in rad/s.
    """

    kp: float
    ki: float
    omega_n: float


def design_pi_gains(settling_time: float, damping: float) -> PllGains:
    """PI gains that place the linearised SRF-PLL poles for a given settling time and damping.

    With amplitude normalisation the phase detector is ``sin(theta - theta_hat) ~ theta - theta_hat``, so the loop
    is ``theta_hat = (kp + ki/s)/s * (theta - theta_hat)`` with the closed-loop characteristic polynomial
    ``s^2 + kp s + ki = s^2 + 2 zeta wn s + wn^2``.  The 2 % settling-time rule of a second-order system,
    ``t_s = 4 / (zeta wn)``, fixes ``wn = 4 / (zeta t_s)``, hence

        ``kp = 2 zeta wn = 8 / t_s``,   ``ki = wn^2 = (4 / (zeta t_s))^2``.

    Parameters
    ----------
    settling_time : float
        2 % settling time of the linearised loop in s (> 0).
    damping : float
        Damping ratio zeta of the linearised loop (> 0).

    Returns
    -------
    PllGains
    """
    if not (math.isfinite(settling_time) and settling_time > 0.0):
        raise ValueError(f"settling_time must be a finite value > 0 s, got {settling_time!r}")
    if not (math.isfinite(damping) and damping > 0.0):
        raise ValueError(f"damping must be a finite value > 0, got {damping!r}")
    omega_n = 4.0 / (damping * settling_time)
    return PllGains(kp=2.0 * damping * omega_n, ki=omega_n * omega_n, omega_n=omega_n)


class SogiPll:
    """Frequency-adaptive SOGI-SRF-PLL for a single-phase voltage, one call of :meth:`step` per sample.

    Design rule
    -----------
    * SOGI-QSG with gain ``k`` (default sqrt(2), i.e. damping k/2 = 0.707): its envelope settles with the rate
      ``k w0 / 2`` (3.75 ms time constant at 60 Hz), which is its effective bandwidth as seen by the PLL.
    * PI loop filter from :func:`design_pi_gains`: ``kp = 8 / t_s``, ``ki = (4 / (zeta t_s))^2`` for the 2 % settling
      time ``t_s`` and damping ``zeta`` (defaults 0.05 s = 3 cycles at 60 Hz and zeta = 1, i.e. ``wn = 80 rad/s``).
      The PLL decay rate ``4 / t_s`` must stay below ``k w0 / 2`` by the factor ``MIN_BANDWIDTH_SEPARATION`` (2);
      the defaults give 80 rad/s against 267 rad/s.  A :class:`ValueError` names the shortest allowed ``t_s``.
    * The phase-detector output ``v_q`` is divided by the SOGI amplitude ``sqrt(v_alpha^2 + v_beta^2)`` (floored at
      ``v_floor``) so that the loop dynamics do not depend on the grid voltage (sags, start-up).

    Discretisation
    ---------------------------
    * SOGI: trapezoidal (Tustin) rule on its state equations, with the centre frequency pre-warped,
      ``w_c = (2/Ts) tan(w Ts / 2)``, so that the discrete SOGI has unit gain and exactly 90 deg between
      ``v_alpha`` and ``v_beta`` at ``w``.  Forward Euler would leave about 1 deg of steady phase error
      (1.08 deg measured: one sample of phase at 60 Hz).
    * PI integral state: backward-Euler accumulation; phase: ``theta[n+1] = theta[n] + w[n] Ts``.  Both are exact
      sums for a constant frequency, and the loop (type 2) drives the steady phase error to zero.
    * Frequency adaptation: the SOGI of sample ``n`` is tuned to the PLL frequency of sample ``n - 1``.
    * Frequency clamp: the estimate is kept in ``[f_min, f_max]`` (conditional integration as anti-windup), so a
      lost or absent voltage cannot drive the SOGI towards 0 Hz.

    Parameters
    ----------
    ts : float
        Sample period in s (the plant's Ts; ``ts``, ``f_nominal`` and ``v_nominal`` come from the system file, so
        they have no defaults).  The keyword defaults below are those of :class:`PllSettings` (= ``config/pll.yaml``).
    f_nominal : float
        Nominal grid frequency in Hz (initial frequency estimate).
    v_nominal : float
        Nominal RMS voltage in V (sets the amplitude-normalisation floor).
    k : float
        SOGI gain (dimensionless, > 0).
    settling_time : float
        2 % settling time of the linearised PLL in s.
    damping : float
        Damping ratio of the linearised PLL.
    v_floor_pu : float
        Amplitude-normalisation floor as a fraction of ``v_nominal``; below it the loop gain falls proportionally.
    f_min_pu, f_max_pu : float
        Frequency clamp as fractions of ``f_nominal``.
    theta0 : float
        Initial phase estimate in rad.

    Notes
    -----
    :meth:`step` uses plain floats and :mod:`math` only: it runs 20 000 times per simulated second.
    """

    def __init__(
        self,
        ts: float,
        f_nominal: float,
        v_nominal: float,
        *,
        k: float = _DEFAULT.k,
        settling_time: float = _DEFAULT.settling_time,
        damping: float = _DEFAULT.damping,
        v_floor_pu: float = _DEFAULT.v_floor_pu,
        f_min_pu: float = _DEFAULT.f_min_pu,
        f_max_pu: float = _DEFAULT.f_max_pu,
        theta0: float = 0.0,
    ) -> None:
        for name, value in (("ts", ts), ("f_nominal", f_nominal), ("v_nominal", v_nominal), ("k", k),
                            ("v_floor_pu", v_floor_pu)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"SogiPll: '{name}' must be a finite value > 0, got {value!r}")
        if not (math.isfinite(f_min_pu) and math.isfinite(f_max_pu) and 0.0 < f_min_pu < 1.0 < f_max_pu):
            raise ValueError(f"SogiPll: need 0 < f_min_pu < 1 < f_max_pu, got f_min_pu={f_min_pu!r}, "
                             f"f_max_pu={f_max_pu!r}")
        if f_max_pu * f_nominal * ts >= 0.25:
            raise ValueError(f"SogiPll: ts={ts!r} s is too long for f_max={f_max_pu * f_nominal:g} Hz "
                             "(need at least 4 samples per cycle)")
        if not math.isfinite(theta0):
            raise ValueError(f"SogiPll: 'theta0' must be finite, got {theta0!r}")
        gains = design_pi_gains(settling_time, damping)
        sogi_rate = k * TWO_PI * f_nominal / 2.0
        if 4.0 / settling_time * MIN_BANDWIDTH_SEPARATION > sogi_rate:
            raise ValueError(
                f"SogiPll: settling_time={settling_time!r} s makes the PLL too fast for the SOGI (k={k:g}): the PLL "
                f"decay rate 4/t_s must be <= k*w0/2 / {MIN_BANDWIDTH_SEPARATION:g}; use settling_time >= "
                f"{4.0 * MIN_BANDWIDTH_SEPARATION / sogi_rate:.4g} s or a larger k")
        self.ts = ts
        self.f_nominal = f_nominal
        self.v_nominal = v_nominal
        self.k = k
        self.gains = gains
        self._omega0 = TWO_PI * f_nominal
        self._omega_min = f_min_pu * self._omega0
        self._omega_max = f_max_pu * self._omega0
        self._amp_floor = v_floor_pu * v_nominal * math.sqrt(2.0)
        self._kp = gains.kp
        self._ki_ts = gains.ki * ts
        self._half_ts = 0.5 * ts
        self._theta0 = theta0 % TWO_PI
        self.reset()

    @classmethod
    def from_settings(
        cls, settings: PllSettings, ts: float, f_nominal: float, v_nominal: float, theta0: float = 0.0
    ) -> SogiPll:
        """Build a PLL tuned by ``settings`` (e.g. ``load_config().pll``).

        For the given sample period (s), nominal frequency (Hz) and nominal RMS voltage (V).
        """
        return cls(ts, f_nominal, v_nominal, theta0=theta0, **settings.model_dump())

    def reset(self) -> None:
        """Return to the cold-start state: SOGI empty, frequency nominal, phase ``theta0``."""
        self._x_alpha = 0.0
        self._x_beta = 0.0
        self._v_prev = 0.0
        self._integral = 0.0  # rad/s, frequency deviation held by the PI integrator
        self._omega = self._omega0
        self._theta = self._theta0

    def step(self, v_pcc: float) -> tuple[float, float, float]:
        """Process one sample of the PCC voltage.

        Parameters
        ----------
        v_pcc : float
            Instantaneous PCC voltage in V at this sample.

        Returns
        -------
        theta : float
            Estimated phase in rad, in [0, 2 pi), of this sample: ``v_pcc ~ v_rms sqrt(2) sin(theta)``.
        v_rms : float
            Estimated RMS value of the fundamental in V.
        freq : float
            Estimated frequency in Hz; the phase of the next sample is ``theta + 2 pi freq ts``.
        """
        # SOGI, Tustin with pre-warping: a = w_c Ts/2 = tan(w Ts/2).
        a = math.tan(self._omega * self._half_ts)
        ka = self.k * a
        x_alpha = self._x_alpha
        x_beta = self._x_beta
        r_alpha = (1.0 - ka) * x_alpha - a * x_beta + ka * (v_pcc + self._v_prev)
        r_beta = a * x_alpha + x_beta
        inv_det = 1.0 / (1.0 + ka + a * a)
        v_alpha = (r_alpha - a * r_beta) * inv_det
        v_beta = (a * r_alpha + (1.0 + ka) * r_beta) * inv_det
        self._x_alpha = v_alpha
        self._x_beta = v_beta
        self._v_prev = v_pcc

        amplitude = math.sqrt(v_alpha * v_alpha + v_beta * v_beta)
        theta = self._theta
        error = (v_alpha * math.cos(theta) + v_beta * math.sin(theta)) / (
            amplitude if amplitude > self._amp_floor else self._amp_floor)

        integral = self._integral + self._ki_ts * error
        omega = self._omega0 + self._kp * error + integral
        if omega > self._omega_max:
            omega = self._omega_max
        elif omega < self._omega_min:
            omega = self._omega_min
        else:
            self._integral = integral
        self._omega = omega
        theta_next = theta + omega * self.ts
        self._theta = theta_next - TWO_PI if theta_next >= TWO_PI else theta_next
        return theta, amplitude * 0.7071067811865476, omega / TWO_PI
