"""phrod's FMUs in an importer we did not write (FMPy, from PyPI): both versions validate, and
FMPy stepping them equals ``phrod.run`` of the same scenario to 1e-12 relative, open loop with
hysteresis (the scenario's sine given as an input table) and closed loop (the IDA-PBC inside).

The FMUs are exported by the ``phrod`` executable and its ``libphrod_fmu.so``, both built by
the README's ``cargo test --release --workspace`` (into ``target/release`` and its ``deps``,
where ``phrod fmu`` looks), or named by ``PHROD_CLI`` and ``PHROD_FMU_LIBRARY``.
"""

from __future__ import annotations

import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import phrod

ROOT = pathlib.Path(__file__).resolve().parents[3]
CLI = pathlib.Path(os.environ.get("PHROD_CLI", ROOT / "target" / "release" / "phrod"))

SINE = """
name = "sine"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[time]
duration_s = 0.004
dt_s = 1e-5
[piezo]
preset = "paper"
[piezo.hysteresis]
stiffness_n_per_m = [2297.61, 2297.61, 2297.61]
threshold_n = [1.1808e-3, 2.3616e-3, 3.5423e-3]
slip_time_s = 1e-3
[voltage]
x = { kind = "sine", amplitude = 50.0, frequency_hz = 200 }
[output]
record_every = 1
shape_snapshots = 0
"""

LOOP = """
name = "loop"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[piezo]
preset = "paper"
[time]
duration_s = 0.02
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 2000.0
k_tilde_unit = "mN/m"
b_tilde_n_s_per_m = 1.0
rate_hz = 10000
[reference]
x = { kind = "step", at_s = 0.0, after = 2e-6 }
[output]
record_every = 1
shape_snapshots = 0
"""

RELEASE = """
name = "release"
[rod]
preset = "paper_fiber"
[discretization]
cells = 10
[time]
duration_s = 0.005
dt_s = 1e-5
[initial]
tip_displacement_m = [20e-6, 5e-6, 0.0]
[output]
record_every = 1
shape_snapshots = 0
"""

# FMU output -> phrod.run trajectory column
COLUMNS = {"tip_x": "tip_x_m", "tip_y": "tip_y_m", "tip_z": "tip_z_m"}


def export(tmp_path: pathlib.Path, text: str, *args: str) -> dict:
    if not CLI.is_file():
        pytest.fail(f"{CLI} is missing: run `cargo build --release --workspace` (or set PHROD_CLI)")
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(text)
    out = tmp_path / "fmu"
    done = subprocess.run([str(CLI), "fmu", str(scenario), "--out", str(out), *args],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    name = text.split('"')[1]
    return {v: out / f"{name}-fmi{v}.fmu" for v in (2, 3)}


def compare(result: np.ndarray, run: phrod.RunResult, dt: float) -> None:
    t_run = run.trajectory["time_s"]
    # FMPy records t = 0 and every communication point; the run records every step too
    rows = {round(t / dt): i for i, t in enumerate(t_run)}
    checked = 0
    for row in result:
        k = round(row["time"] / dt)
        if k not in rows:
            continue
        for out, col in COLUMNS.items():
            want = run.trajectory[col][rows[k]]
            got = row[out]
            assert abs(got - want) <= 1e-12 * max(abs(want), 1e-9), (out, row["time"], got, want)
        checked += 1
    assert checked >= len(t_run) - 2, (checked, len(t_run))


def test_both_fmus_validate_in_fmpy(tmp_path):
    fmus = export(tmp_path, SINE, "--open-loop")
    for path in fmus.values():
        assert validate_fmu(str(path)) == [], path


def fmpy_equals_phrod_run(tmp_path, text: str, dt: float, duration: float, *args: str,
                          table=None) -> dict:
    """Export `text`, run it with phrod.run and step each FMU with FMPy (at dt, `table` as
    input): every FMU output equals the run's column to 1e-12. Returns FMPy's results."""
    fmus = export(tmp_path, text, *args)
    run = phrod.run(str(tmp_path / "scenario.toml"))
    results = {}
    for version, path in fmus.items():
        res = simulate_fmu(str(path), start_time=0.0, stop_time=duration, step_size=dt,
                           output_interval=dt, input=table, output=list(COLUMNS))
        compare(res, run, dt)
        results[version] = res
    assert np.array_equal(results[2]["tip_x"], results[3]["tip_x"]), "FMI 2 and 3 agree"
    return results


def test_fmpy_open_loop_with_the_scenario_sine_as_input_equals_phrod_run(tmp_path):
    dt, duration = 1e-5, 0.004
    # the schedule holds the sine at the step's midpoint: give FMPy that value at each step
    t = np.arange(0, round(duration / dt) + 1) * dt
    table = np.array([(ti, 50.0 * math.sin(2 * math.pi * 200 * (ti + 0.5 * dt))) for ti in t],
                     dtype=[("time", np.float64), ("voltage_x", np.float64)])
    res = fmpy_equals_phrod_run(tmp_path, SINE, dt, duration, "--open-loop", table=table)
    assert np.ptp(res[2]["tip_x"]) > 1e-6, "the sine moves the tip"


def test_fmpy_closed_idapbc_loop_equals_phrod_run(tmp_path):
    res = fmpy_equals_phrod_run(tmp_path, LOOP, 1e-4, 0.02)
    assert res[2]["tip_x"][-1] - res[2]["tip_x"][0] > 1e-8, "the loop steps the tip"


def test_fmpy_release_of_a_clamped_fiber_equals_phrod_run(tmp_path):
    res = fmpy_equals_phrod_run(tmp_path, RELEASE, 1e-5, 0.005)
    assert abs(res[2]["tip_x"][0] - 20e-6) < 1e-9, "it starts deflected"


def test_a_step_that_is_not_a_multiple_of_dt_is_an_fmpy_error(tmp_path):
    fmus = export(tmp_path, SINE, "--open-loop", "--fmi", "2")
    with pytest.raises(Exception, match="Error|error|Failed|failed"):
        simulate_fmu(str(fmus[2]), stop_time=0.001, step_size=1.5e-5, output_interval=1.5e-5)


def test_fmpy_serialized_state_continues_bit_for_bit_in_a_new_instance(tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    fmus = export(tmp_path, SINE, "--open-loop")
    dt = 1e-5
    for version, path in fmus.items():
        md = read_model_description(str(path))
        unzipped = extract(str(path), unzipdir=str(tmp_path / f"unzipped{version}"))
        slave = FMU2Slave if version == 2 else FMU3Slave

        def started(name):
            f = slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            f.instantiate()
            if version == 2:
                f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
            return f

        def set_voltage(f, v):
            (f.setReal if version == 2 else f.setFloat64)([1], [v])

        def tip(f):
            return (f.getReal if version == 2 else f.getFloat64)([10, 13, 27])

        a = started("a")
        for k in range(50):
            set_voltage(a, 5.0 * (k // 10))
            a.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
        if version == 2:
            state = a.getFMUstate()
            data = a.serializeFMUstate(state)
            a.freeFMUstate(state)
        else:
            state = a.getFMUState()
            data = a.serializeFMUState(state)
            a.freeFMUState(state)
        for k in range(50, 80):
            a.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
        want = tip(a)
        a.terminate()
        a.freeInstance()
        b = started("b")
        if version == 2:
            state = b.deSerializeFMUstate(data)
            b.setFMUstate(state)
            b.freeFMUstate(state)
        else:
            state = b.deserializeFMUState(data)
            b.setFMUState(state)
            b.freeFMUState(state)
        for k in range(50, 80):
            b.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
        assert tip(b) == want, version
        b.terminate()
        b.freeInstance()


def test_the_python_idapbc_around_the_open_loop_fmu_equals_the_built_in_law(tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "closed_loop_fmpy", ROOT / "examples" / "fmu" / "closed_loop_fmpy.py")
    example = importlib.util.module_from_spec(spec)
    import sys

    sys.modules[spec.name] = example  # dataclasses look their module up
    spec.loader.exec_module(example)
    text = LOOP.replace("rate_hz = 10000", 'rate_hz = 10000\nvelocity_estimator = "filtered_difference"\nestimator_cutoff_hz = 500')
    fmus = export(tmp_path, text, "--open-loop")
    run = phrod.run(str(tmp_path / "scenario.toml"))
    want = run.trajectory["tip_x_m"]
    for path in fmus.values():
        got = example.close_loop(str(path), 0.02, example.Law(reference_m=2e-6))
        assert len(got["tip_x_m"]) == len(want) - 1
        for k, (g, w) in enumerate(zip(got["tip_x_m"], want)):
            assert abs(g - w) <= 1e-12 * max(abs(w), 1e-9), (k, g, w)
        assert got["tip_x_m"][-1] > 1e-8, "the loop moves the tip"
