"""``plant_open_loop``: drive the plant model open loop and report what the simulation actually did.

The bridge voltage is the one the transfer functions say injects a wanted current:
``V_inv = (I_want + G_Th(jw0) V_Th) / G_inv(jw0)`` (eq. (4) solved for V_inv), applied with the same one-sample
delay a controller board has (compensated by advancing its phase one period).
"""

from __future__ import annotations

import argparse
import cmath
import math
import sys
import time

import numpy as np

from gfvsi_interfaces.schema import Measurement

from .closed_loop import simulate
from .model import transfer_functions
from .parameters import ParameterError, load_parameters
from .simulator import InverterPlant


def _phasor(samples: np.ndarray, t: np.ndarray, omega: float) -> complex:
    """Complex amplitude ``A`` of ``Im(A exp(j omega t))`` over a whole number of cycles."""
    return complex(2.0j * np.mean(samples * np.exp(-1j * omega * t)))


def main(argv: list[str] | None = None) -> int:
    """Run the ``plant_open_loop`` executable: simulate, print wanted against simulated current; return 0."""
    parser = argparse.ArgumentParser(
        prog="plant_open_loop",
        description=__doc__.split("\n\n")[0].replace("``", ""),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--system", help="system YAML (default: the shipped Table I file)")
    parser.add_argument("--power", type=float, default=1.0, help="apparent power to inject, pu of s_rated")
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time, s")
    parser.add_argument("--bridge", choices=("averaged", "switched"), default="averaged")
    parser.add_argument("--l-th", type=float, default=0.0, help="Thevenin inductance, H")
    parser.add_argument("--r-th", type=float, default=0.0, help="Thevenin resistance, Ohm")
    args = parser.parse_args(argv)
    try:
        params = load_parameters(args.system)
        plant = InverterPlant(params, args.l_th, args.r_th, args.bridge)
    except ParameterError as error:
        parser.error(str(error))
    if not 0.0 <= args.power <= 1.5 or args.duration < 0.1:
        parser.error("--power must be in [0, 1.5] pu and --duration at least 0.1 s")

    omega, ts = params.omega0, params.ts
    g_inv, g_th = transfer_functions(params, args.l_th, args.r_th)
    i_want = args.power * params.i_rated_peak * cmath.exp(-1j * math.acos(params.pf))  # lagging current, Q > 0
    v_th = math.sqrt(2.0) * params.v_rms
    v_inv: complex = (i_want + g_th(1j * omega) * v_th) / g_inv(1j * omega)
    amplitude, phase = abs(v_inv), cmath.phase(v_inv)

    def command(sample: Measurement) -> float:
        # Computed at t_k, held over [t_{k+1}, t_{k+2}): sample its middle, t_k + 1.5 ts.
        return amplitude * math.sin(omega * (sample.t + 1.5 * ts) + phase)

    n_steps = round(args.duration / ts)
    print(
        f"plant_open_loop: {args.bridge} bridge, L_Th = {args.l_th * 1e3:.3f} mH, R_Th = {args.r_th:.3f} Ohm, "
        f"{n_steps} steps of {ts * 1e6:.0f} us; command {amplitude:.1f} V peak at {math.degrees(phase):.2f} deg"
    )
    start = time.perf_counter()
    measurements, _ = simulate(plant, command, n_steps)
    elapsed = time.perf_counter() - start
    window = round(6 / params.f0 / ts)  # the last six cycles, after the filter transient
    data = np.array([(m.t, m.i_inv, m.v_th) for m in measurements[-window:]])
    i_phasor = _phasor(data[:, 1], data[:, 0], omega)
    v_phasor = _phasor(data[:, 2], data[:, 0], omega)  # the grid emf, which the wanted current refers to
    power = 0.5 * v_phasor * i_phasor.conjugate()
    rows = [
        ("i_inv amplitude, A", abs(i_want), abs(i_phasor)),
        ("i_inv phase vs v_th, deg", math.degrees(cmath.phase(i_want)), math.degrees(cmath.phase(i_phasor / v_phasor))),
        ("P at v_th, W", args.power * params.s_rated * params.pf, power.real),
        ("Q at v_th, var", args.power * params.s_rated * math.sin(math.acos(params.pf)), power.imag),
    ]
    print(f"{'quantity':<28}{'wanted':>12}{'simulated':>12}")
    for name, wanted, got in rows:
        print(f"{name:<28}{wanted:>12.2f}{got:>12.2f}")
    print(f"tripped: {plant.tripped} {plant.trip_reason}".rstrip())
    print(f"{n_steps / elapsed:,.0f} steps/s in process ({n_steps * ts / elapsed:.1f}x real time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
