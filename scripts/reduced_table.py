"""The reduced model against the full nonlinear one: the table of docs/linear.md (Reduced model).

For k = 1..10 modes per plane on the paper's set point (Fig. 12), spiral (Fig. 13) and the
resonant Lissajous scan: the RMS tip difference from the full model over the run, relative to
the RMS tip motion, the Bode error against the full linearization (1 Hz to 1 kHz), and the wall
time per step; then the Lissajous scan's voltage raised until the geometric nonlinearity makes
the reduced model (10 modes) differ from the full model by more than 1 %.

    .venv/bin/python scripts/reduced_table.py
"""

from pathlib import Path

import numpy as np

import phrod

ROOT = Path(__file__).resolve().parents[1]
CASES = [
    ("set point (Fig. 12)", ROOT / "examples/paper/fig12_setpoint_2d.toml", {}),
    ("spiral (Fig. 13)", ROOT / "examples/paper/fig13_spiral.toml", {}),
    ("Lissajous 84/85.5 Hz, 2 V", ROOT / "examples/lissajous_scan.toml", {}),
]


def tip(run):
    t = run.trajectory
    return np.stack([t["tip_x_m"], t["tip_y_m"]], axis=1)


def relative_difference(full, red):
    a, b = tip(full), tip(red)
    motion = a - a[0]
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1)) / np.mean(np.sum(motion**2, axis=1))))


def reduced(k):
    return {"model.kind": "reduced", "model.modes": k}


def main():
    bode_full = phrod.bode(CASES[0][1], 1.0, 1000.0, 200)
    print("| k | states | " + " | ".join(name for name, _, _ in CASES) + " | Bode 1-1000 Hz | us/step (spiral) |")
    print("|---|---|" + "---|" * len(CASES) + "---|---|")
    fulls = [phrod.run(path, set=extra) for _, path, extra in CASES]
    print(
        "| full | %d | " % (4 + 12 * 20)
        + " | ".join("0" for _ in CASES)
        + " | 0 | %.2f |" % fulls[1].summary["microseconds_per_step"]
    )
    for k in range(1, 11):
        cells = []
        speed = 0.0
        for (name, path, extra), full in zip(CASES, fulls):
            r = phrod.run(path, set={**extra, **reduced(k)})
            cells.append("%.1e" % relative_difference(full, r))
            if "spiral" in name:
                speed = r.summary["microseconds_per_step"]
        b = phrod.bode(CASES[0][1], 1.0, 1000.0, 200, set=reduced(k))
        err = max(
            float(np.max(np.abs(b["tip_%s_magnitude_m_per_v" % a] / bode_full["tip_%s_magnitude_m_per_v" % a] - 1)))
            for a in "xy"
        )
        print("| %d | %d | %s | %.1e | %.2f |" % (k, 4 + 4 * k, " | ".join(cells), err, speed))
    print()
    print("| Lissajous voltage (V) | tip amplitude (um) | reduced (10 modes) vs full |")
    print("|---|---|---|")
    path = CASES[2][1]
    for volts in [2, 5, 10, 20, 40, 80]:
        amp = {"voltage.x.amplitude": float(volts), "voltage.y.amplitude": float(volts)}
        full = phrod.run(path, set=amp)
        red = phrod.run(path, set={**amp, **reduced(10)})
        a = tip(full)
        print("| %d | %.0f | %.2e |" % (volts, 1e6 * np.max(np.abs(a[:, 0] - a[0, 0])), relative_difference(full, red)))


if __name__ == "__main__":
    main()
