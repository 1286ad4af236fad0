"""The paper's IDA-PBC law closed in Python around phrod's open-loop FMU, stepped by FMPy at
the law's 10 kHz: the way a controller designer uses the scanner as a plant of their own.

    cargo build --release --workspace
    target/release/phrod fmu examples/paper/fig14_ktilde_2000.toml --open-loop --out out/fmu
    .venv/bin/python examples/fmu/closed_loop_fmpy.py out/fmu/fig14_ktilde_2000-fmi2.fmu --duration 0.5

writes ``closed_loop_fmpy.csv`` (time, reference, tip, tube position, voltage) beside the FMU
and prints the tip's final error. The law (Perez Ayala, Wu, Rabenorosoa, Le Gorrec,
"Energy-based modeling and control of a piezo tube actuated optical fiber", IEEE/ASME Trans.
Mechatronics 28(1), 2023, doi:10.1109/TMECH.2022.3199566, eq. 41) per axis:

    V = (K~ (p* - tip) + K p + (b - b~) q) / k_f

with p the tube's measured position, q its velocity from the backward difference through a
first-order low-pass (cutoff f_c, pole a = exp(-2 pi f_c T)), K, b, k_f the tube's stiffness,
damping and force factor (the paper's Table III, phrod's "paper" preset). With the same
settings the loop equals phrod's built-in law (``law = "idapbc"``) to round-off:
``crates/phrod-py/tests/test_fmu.py`` checks it.
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
from dataclasses import dataclass
from typing import Dict, List

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


@dataclass
class Tube:
    """The tube's axis as the law knows it (paper Table III: phrod's "paper" preset)."""

    stiffness_n_per_m: float = 27.5713e3
    damping_n_s_per_m: float = 0.2821
    force_factor_n_per_v: float = 0.7557 / 200.0


@dataclass
class Law:
    """IDA-PBC gains and the velocity estimator, as in examples/paper/fig14_ktilde_2000.toml."""

    k_tilde_n_per_m: float = 2000.0 * 1e-3  # K~ = 2000 read in mN/m
    b_tilde_n_s_per_m: float = 1.0
    rate_hz: float = 10000.0
    cutoff_hz: float = 500.0
    reference_m: float = 5e-6  # a step of the tip in x at t = 0


def close_loop(fmu_path: str, duration_s: float, law: Law = Law(), tube: Tube = Tube()
               ) -> Dict[str, List[float]]:
    """Step the open-loop FMU at the law's period, the voltages computed here from its outputs.
    Returns the columns of the CSV (SI units)."""
    md = read_model_description(fmu_path)
    version = 2 if md.fmiVersion.startswith("2") else 3
    names = {v.name: v.valueReference for v in md.modelVariables}
    period = 1.0 / law.rate_hz
    unzipped = extract(fmu_path)
    slave = (FMU2Slave if version == 2 else FMU3Slave)(
        guid=md.guid, unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="idapbc")
    get = slave.getReal if version == 2 else slave.getFloat64
    put = slave.setReal if version == 2 else slave.setFloat64
    slave.instantiate()
    if version == 2:
        slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    outputs = [names["tip_x"], names["tip_y"], names["tube_x"], names["tube_y"]]
    a = math.exp(-2.0 * math.pi * law.cutoff_hz * period)
    tip, piezo = [0.0, 0.0], [0.0, 0.0]
    values = get(outputs)
    last = [values[2], values[3]]  # the estimator starts at rest at the first position
    q = [0.0, 0.0]
    reference = [law.reference_m, 0.0]
    columns: Dict[str, List[float]] = {k: [] for k in (
        "time_s", "reference_x_m", "tip_x_m", "tip_y_m", "tube_x_m", "voltage_x_v", "voltage_y_v")}
    steps = round(duration_s / period)
    for k in range(steps):
        t = k * period
        values = get(outputs)
        tip, piezo = values[0:2], values[2:4]
        volts = [0.0, 0.0]
        for axis in range(2):
            d = (piezo[axis] - last[axis]) / period
            last[axis] = piezo[axis]
            q[axis] = a * q[axis] + (1.0 - a) * d
            force = (law.k_tilde_n_per_m * (reference[axis] - tip[axis])
                     + tube.stiffness_n_per_m * piezo[axis]
                     + (tube.damping_n_s_per_m - law.b_tilde_n_s_per_m) * q[axis]
                     + 0.0)
            volts[axis] = force / tube.force_factor_n_per_v
        put([names["voltage_x"], names["voltage_y"]], volts)
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=period)
        for name, value in zip(columns, (t, reference[0], tip[0], tip[1], piezo[0], *volts)):
            columns[name].append(value)
    slave.terminate()
    slave.freeInstance()
    return columns


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", help="an open-loop FMU of phrod (phrod fmu SCENARIO --open-loop)")
    parser.add_argument("--duration", type=float, default=0.5, help="simulated time, s")
    args = parser.parse_args()
    columns = close_loop(args.fmu, args.duration)
    out = pathlib.Path(args.fmu).with_name("closed_loop_fmpy.csv")
    with out.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        w.writerows(zip(*columns.values()))
    error = columns["reference_x_m"][-1] - columns["tip_x_m"][-1]
    print(f"{len(columns['time_s'])} steps of the IDA-PBC loop through FMPy; "
          f"tip error at t = {args.duration} s: {error * 1e6:.4f} um; written {out}")


if __name__ == "__main__":
    main()
