"""Modes and frequency response of the paper's fiber on the piezo tube, plotted with
matplotlib: the first mode shapes of the clamped fiber and the Bode plot of tip and tube per
volt.

Run:  .venv/bin/python examples/python/modes_bode.py    (writes modes.png and bode.png here)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import phrod

HERE = Path(__file__).resolve().parent
FIBER = {
    "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.005}},
    "discretization": {"cells": 40},
}

m = phrod.modes(FIBER, count=6)
print("mode  frequency (Hz)  damping ratio  kind")
for i, (f, z, k) in enumerate(zip(m["frequencies_hz"], m["damping_ratios"], m["kinds"]), 1):
    print(f"{i:4d}  {f:14.3f}  {z:13.3e}  {k}")
print(f"Euler-Bernoulli first bending frequency: {m['euler_bernoulli_first_hz']:.3f} Hz")

fig, ax = plt.subplots(figsize=(7, 4))
s_mm = 1e3 * m["s_m"]
for i in range(0, 6, 2):  # one of each lateral pair
    shape = m["shapes"][i]
    lateral = shape[:, 0] if np.abs(shape[:, 0]).max() >= np.abs(shape[:, 1]).max() else shape[:, 1]
    ax.plot(s_mm, lateral, label=f"mode {i + 1}: {m['frequencies_hz'][i]:.1f} Hz")
ax.set_xlabel("arc length s (mm)")
ax.set_ylabel("lateral displacement (normalized)")
ax.legend(loc="lower left")
fig.tight_layout()
fig.savefig(HERE / "modes.png", dpi=120)

scanner = dict(FIBER, piezo={"preset": "paper"}, discretization={"cells": 20})
b = phrod.bode(scanner, 10.0, 5000.0, 400)
fig, (mag, ph) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
for what in ("tip", "piezo"):
    mag.loglog(b["frequency_hz"], 1e6 * b[f"{what}_x_magnitude_m_per_v"], label=f"{what} / V_x")
    ph.semilogx(b["frequency_hz"], np.unwrap(np.radians(b[f"{what}_x_phase_deg"])) * 180 / np.pi, label=f"{what} / V_x")
mag.set_ylabel("displacement per volt (um/V)")
ph.set_ylabel("phase (deg)")
ph.set_xlabel("frequency (Hz)")
mag.legend(loc="lower left")
fig.tight_layout()
fig.savefig(HERE / "bode.png", dpi=120)
print("coupled modes (Hz):", np.round(b["coupled_modes_hz"][:4], 2))
print(f"plots: {HERE / 'modes.png'}, {HERE / 'bode.png'}")
