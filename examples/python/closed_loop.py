"""Close the loop from Python: the paper's IDA-PBC (eq. 43) written as a plain Python function,
sampled at 10 kHz on the fiber scanner, against the built-in law on the same scenario.

    beta = K~ (p* - p_tip) + K p_pzt + (b - b~) q_pzt,   V = beta / k_f   (held over 1e-4 s)

With the true tube velocity (velocity_estimator = "true") the Python loop does the same
arithmetic as the built-in one, so the two trajectories agree to the last bit; the run also
prints what a Python controller costs per step.

Run:  .venv/bin/python examples/python/closed_loop.py
"""

import time
from pathlib import Path

import numpy as np

import phrod

HERE = Path(__file__).resolve().parent
SCENARIO = {
    "name": "python_idapbc",
    "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.005}},
    "discretization": {"cells": 20},
    "time": {"duration_s": 1.0, "dt_s": 1e-4},
    "piezo": {"preset": "paper"},
    "output": {"record_every": 1, "shape_snapshots": 0},
}
K_TILDE, B_TILDE = 2.0, 1.0  # N/m and N s/m (the paper's K~ = 2000 read in mN/m)
K, B, KF = 27.5713e3, 0.2821, 0.7557 / 200.0  # the paper's tube (preset "paper")
REFERENCE = (5e-6, 0.0)  # m, a set point from t = 0


def ida_pbc(tip, piezo, reference):
    """The paper's law per axis: the voltages to hold until the next sample."""
    volts = []
    for a in range(2):
        force = K_TILDE * (reference[a] - tip[a]) + K * piezo[a] + (B - B_TILDE) * piezo[2 + a]
        volts.append(force / KF)
    return tuple(volts)


def python_loop():
    sim = phrod.Simulation.from_dict(SCENARIO)
    steps = round(1.0 / sim.dt)
    tip_x = np.empty(steps + 1)
    tip_x[0] = sim.tip[0]
    start = time.perf_counter()
    for i in range(steps):
        # 10 kHz control on a 1e-4 s step: a sample before every step
        sim.step(voltage=ida_pbc(sim.tip, sim.piezo, REFERENCE))
        tip_x[i + 1] = sim.tip[0]
    return tip_x, time.perf_counter() - start


def built_in():
    d = dict(SCENARIO)
    d["control"] = {
        "law": "idapbc",
        "k_tilde": K_TILDE,
        "b_tilde_n_s_per_m": B_TILDE,
        "rate_hz": 10000.0,
        "velocity_estimator": "true",
    }
    d["reference"] = {"set_points": [[0.0, REFERENCE[0], REFERENCE[1]]]}
    start = time.perf_counter()
    r = phrod.run(d)
    return r.trajectory["tip_x_m"], time.perf_counter() - start


if __name__ == "__main__":
    ours, t_py = python_loop()
    theirs, t_rs = built_in()
    diff = np.max(np.abs(ours - theirs))
    print(f"1 s at 10 kHz with the controller in Python: {t_py:.3f} s of wall time")
    print(f"the built-in IDA-PBC (phrod.run):           {t_rs:.3f} s")
    print(f"largest difference of the tip trajectories: {diff:.3e} m (tip at t = 1 s: {ours[-1] * 1e6:.4f} um)")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        t = np.arange(ours.size) * 1e-4
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(t, 1e6 * ours, label="IDA-PBC in Python")
        ax.plot(t, 1e6 * theirs, "--", label="built-in IDA-PBC")
        ax.axhline(1e6 * REFERENCE[0], color="gray", lw=0.8, label="set point")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tip x (um)")
        ax.legend(loc="lower right")
        fig.tight_layout()
        fig.savefig(HERE / "closed_loop.png", dpi=120)
        print(f"plot: {HERE / 'closed_loop.png'}")
    except ImportError:
        pass
