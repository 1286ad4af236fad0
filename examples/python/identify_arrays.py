"""Identification from numpy arrays: a 200 V step of the tube (the paper's Fig. 8 experiment)
simulated with a known stiffness, damping and force factor, 1 % noise added in numpy, and the
three parameters fitted back from the paper's values with Levenberg-Marquardt.

Run:  .venv/bin/python examples/python/identify_arrays.py
"""

import numpy as np

import phrod

TRUTH = {"stiffness_n_per_m": [2.5e4, 2.5e4], "damping_n_s_per_m": [0.35, 0.35], "force_factor_n_per_v": [3.5e-3, 3.5e-3]}
experiment = {
    "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.005}},
    "discretization": {"cells": 10},
    "time": {"duration_s": 0.02, "dt_s": 1e-5},
    "voltage": {"x": {"kind": "step", "at_s": 0.001, "after": 200.0}},
    "output": {"record_every": 1, "shape_snapshots": 0},
}
measured = phrod.run(dict(experiment, piezo=dict(preset="paper", **TRUTH)))
t = measured.trajectory["time_s"]
x = measured.trajectory["piezo_x_m"]
rng = np.random.default_rng(1)
x_noisy = x + 0.01 * (x.max() - x.min()) * rng.standard_normal(x.size)

report = phrod.identify(
    [{"name": "step_200V", "scenario": dict(experiment, piezo={"preset": "paper"}),
      "data": {"time_s": t, "piezo_x_um": 1e6 * x_noisy}}],
    [
        {"key": "piezo.stiffness_n_per_m", "initial": 27571.3, "lower": 1e3, "upper": 1e6},
        {"key": "piezo.damping_n_s_per_m", "initial": 0.2821, "lower": 1e-3, "upper": 10.0},
        {"key": "piezo.force_factor_n_per_v", "initial": 3.7785e-3, "lower": 1e-5, "upper": 1.0},
    ],
)
truth = {"piezo.stiffness_n_per_m": 2.5e4, "piezo.damping_n_s_per_m": 0.35, "piezo.force_factor_n_per_v": 3.5e-3}
print(f"{'parameter':28} {'truth':>12} {'identified':>12} {'rel. std':>10}")
for p in report["parameters"]:
    print(f"{p['name']:28} {truth[p['name']]:12.5g} {p['value']:12.5g} {p['relative_std_error']:10.2e}")
print("fit:", report["experiments"][0]["fit_percent"], "|", report["termination"])
