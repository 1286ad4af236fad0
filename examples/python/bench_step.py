"""What a step costs from Python against the same step from Rust, measured in one run.

The same 5000 steps of the fiber on the tube (Fig. 5 scenario, dt = 1e-5 s) are taken twice
from the same checkpoint: once by Simulation.run_until (the loop in Rust, the GIL released)
and once by a Python loop calling Simulation.step(voltage=...). Fastest of 5 rounds each.

Run:  .venv/bin/python examples/python/bench_step.py
"""

import time
from pathlib import Path

import phrod

ROOT = Path(__file__).resolve().parents[2]
sim = phrod.Simulation.from_toml(ROOT / "examples/paper/fig05_release_60V.toml")
sim.step(voltage=(0.0, 0.0))
start = sim.state
N = 5000
rust, python = [], []
for _ in range(5):
    sim.state = start
    t0 = time.perf_counter()
    sim.run_until(sim.time + N * sim.dt)
    rust.append((time.perf_counter() - t0) / N)
    sim.state = start
    v = (0.0, 0.0)
    t0 = time.perf_counter()
    for _ in range(N):
        sim.step(voltage=v)
    python.append((time.perf_counter() - t0) / N)
r, p = 1e6 * min(rust), 1e6 * min(python)
print(f"step from Rust (run_until):        {r:6.2f} us")
print(f"step from Python (step(voltage=)): {p:6.2f} us")
print(f"cost of the Python call:           {p - r:6.2f} us per step")
