"""PNG figures of a design run: weights (paper Fig. 4a), G and Y (Fig. 5), robustness map over the Delta box."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from inverter_plant.sampled_loop import closed_loop

if TYPE_CHECKING:
    from .pipeline import DesignRun


def save_figures(run: DesignRun, directory: Path) -> list[Path]:
    """Write ``weights.png``, ``g_y_bode.png``, ``robustness_map.png`` into ``directory``."""
    paths = []
    hz = np.geomspace(1.0, 1e5, 2000)
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, weight in run.weights.items():
        ax.semilogx(hz, 20 * np.log10(weight.frequency_response(2 * np.pi * hz).magnitude.ravel()), label=name)
    ax.set(xlabel="frequency (Hz)", ylabel="magnitude (dB)", title="Weighting functions")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    paths.append(directory / "weights.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    ts = run.discrete.dt
    hz_d = np.geomspace(1.0, 0.499 / ts, 1500)
    fig, (mag, phase) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for t in run.tracking:
        loop = closed_loop(run.params, run.discrete, t.l_th, t.r_th)
        response = loop.frequency_response(2 * np.pi * hz_d).complex
        label = f"l_th={t.l_th * 1e3:.2f} mH, r_th={t.r_th:.3f} Ohm"
        for k, (name, style) in enumerate((("G", "-"), ("Y", "--"))):
            values = response[0, k] if k == 0 else -response[0, k]
            mag.semilogx(hz_d, 20 * np.log10(np.abs(values)), style, lw=0.8, label=f"{name} {label}")
            phase.semilogx(hz_d, np.degrees(np.angle(values)), style, lw=0.8)
    mag.set(ylabel="magnitude (dB)", title="Closed loop: I_inv = G I_ref - Y V_th (sampled, with delay)")
    phase.set(xlabel="frequency (Hz)", ylabel="phase (deg)")
    for ax in (mag, phase):
        ax.grid(True, which="both", alpha=0.3)
    mag.legend(fontsize=6)
    paths.append(directory / "g_y_bode.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    radius = run.radius[2]
    fig, ax = plt.subplots(figsize=(5, 4))
    extent = (run.box.r_th(-1) * 1e3, run.box.r_th(1) * 1e3, run.box.l_th(-1) * 1e3, run.box.l_th(1) * 1e3)
    image = ax.imshow(radius, origin="lower", aspect="auto", extent=extent)
    fig.colorbar(image, label="max closed-loop pole radius")
    ax.set(xlabel="r_th (mOhm)", ylabel="l_th (mH)", title="Robustness map (sampled loop)")
    paths.append(directory / "robustness_map.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    return paths
