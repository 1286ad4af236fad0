"""Tests of the Python package against the command line and against the library's own
identities: the same numbers as the CLI, a Python loop that reproduces a built-in law, bitwise
restarts, errors that name the field, and the dtype and shape of every array."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import phrod

ROOT = Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"


def cli() -> Path:
    exe = Path(os.environ.get("PHROD_BIN", ROOT / "target" / "release" / "phrod"))
    if not exe.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "phrod-cli"], cwd=ROOT, check=True
        )
    return exe


def small_scanner(**extra) -> dict:
    d = {
        "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.005}},
        "discretization": {"cells": 10},
        "time": {"duration_s": 0.02, "dt_s": 1e-5},
        "piezo": {"preset": "paper"},
    }
    d.update(extra)
    return d


def test_run_equals_the_cli_csv_and_summary(tmp_path):
    scenario = EXAMPLES / "paper" / "fig09_sine_5Hz.toml"
    out = tmp_path / "cli"
    subprocess.run(
        [str(cli()), "run", str(scenario), "--out", str(out), "--no-plots", "--quiet"],
        check=True,
        capture_output=True,
    )
    r = phrod.run(str(scenario))
    with open(out / "trajectory.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert header == r.columns == list(r.trajectory)
    for j, name in enumerate(header):
        column = r.trajectory[name]
        assert column.shape == (len(body),)
        # the CSV holds the shortest text that reads back as the same double
        ours = list(column)
        theirs = [float(row[j]) for row in body]
        assert ours == theirs, name
    summary = json.loads((out / "summary.json").read_text())
    timing = {"wall_seconds", "preload_wall_seconds", "microseconds_per_step", "real_time_factor"}
    for key, value in summary.items():
        if key not in timing:
            assert r.summary[key] == value, key
    # with out=, the library writes the same files as the CLI
    ours = tmp_path / "python"
    phrod.run(str(scenario), out=ours)
    for name in ("trajectory.csv", "shapes.csv"):
        assert (ours / name).read_bytes() == (out / name).read_bytes(), name
    written = json.loads((ours / "summary.json").read_text())
    for key, value in summary.items():
        if key not in timing:
            assert written[key] == value, key


def test_run_from_a_dict_equals_run_from_the_file():
    text = (EXAMPLES / "fiber_release.toml").read_text()
    import tomllib

    d = tomllib.loads(text)
    a = phrod.run(EXAMPLES / "fiber_release.toml")
    b = phrod.run(d)
    for name in a.columns:
        np.testing.assert_array_equal(a.trajectory[name], b.trajectory[name])


def test_python_feedforward_loop_reproduces_the_built_in_law():
    """The built-in feedforward V = K p* / k_f, sampled at 10 kHz and held, against the same
    law written in Python and fed through Simulation.step: the same trajectory to round-off
    (the same operations in the same order: bit for bit)."""
    reference = {"x": {"kind": "step", "at_s": 0.002, "after": 5e-6}}
    built_in = small_scanner(
        control={"law": "feedforward", "rate_hz": 10000.0}, reference=reference
    )
    r = phrod.run(built_in)
    k, kf = 27.5713e3, 0.7557 / 200.0  # the paper tube (preset "paper")
    sim = phrod.Simulation.from_dict(small_scanner())
    substeps = 10  # 1e-4 s control period over 1e-5 s steps
    tips = [sim.tip[0]]
    volts = (0.0, 0.0)
    steps = round(0.02 / 1e-5)
    for i in range(steps):
        if i % substeps == 0:
            t = i * 1e-5
            ref_x = 5e-6 if t >= 0.002 else 0.0
            volts = ((k * ref_x) / kf, (k * 0.0) / kf)
        sim.step(voltage=volts)
        tips.append(sim.tip[0])
    np.testing.assert_array_equal(np.array(tips), r.trajectory["tip_x_m"])
    np.testing.assert_array_equal(sim.voltage, [r.trajectory["voltage_x_v"][-1], 0.0])


def test_state_get_and_set_restart_a_run_exactly():
    sim = phrod.Simulation.from_dict(
        small_scanner(voltage={"x": {"kind": "sine", "amplitude": 40.0, "frequency_hz": 700.0}})
    )
    sim.run_until(0.004)
    saved = sim.state
    assert isinstance(saved, phrod.State)
    assert saved.time == sim.time and saved.steps == 400
    sim.run_until(0.008)
    first = (sim.state.x, sim.tip, sim.energy)
    sim.state = saved
    assert sim.time == pytest.approx(0.004, abs=0)
    sim.run_until(0.008)
    np.testing.assert_array_equal(first[0], sim.state.x)
    np.testing.assert_array_equal(first[1], sim.tip)
    assert first[2] == sim.energy
    # a state vector starts the ledger anew
    other = phrod.Simulation.from_dict(small_scanner())
    other.state = first[0]
    np.testing.assert_array_equal(other.tip, sim.tip)
    assert other.energy["balance_error"] == 0.0


def test_errors_are_python_exceptions_that_name_the_field():
    bad = small_scanner()
    bad["discretization"] = {"cells": 0}
    with pytest.raises(phrod.PhrodError, match="discretization.cells"):
        phrod.Simulation.from_dict(bad)
    with pytest.raises(ValueError, match="length_m"):
        phrod.run({"rod": {"preset": "paper_fiber", "length_m": -0.03}})
    with pytest.raises(phrod.PhrodError, match="unknown field `colour`"):
        phrod.run({"rod": {"preset": "paper_fiber", "colour": 3}})
    sim = phrod.Simulation.from_dict(small_scanner())
    with pytest.raises(phrod.PhrodError, match="voltage"):
        sim.step(voltage=(math.nan, 0.0))
    with pytest.raises(phrod.PhrodError, match="state has 3 entries"):
        sim.state = np.zeros(3)
    with pytest.raises(FileNotFoundError, match="no/such/file.toml"):
        phrod.Simulation.from_toml("no/such/file.toml")
    with pytest.raises(phrod.PhrodError, match="piezo"):
        phrod.bode({"rod": {"preset": "paper_fiber"}})
    with pytest.raises(phrod.PhrodError, match="points"):
        phrod.bode(small_scanner(), points=1)
    with pytest.raises(TypeError, match="set"):
        phrod.run({"rod": {"preset": "paper_fiber"}, "thing": {1, 2}})
    fixed = phrod.Simulation.from_dict({"rod": {"preset": "paper_fiber"}})
    with pytest.raises(phrod.PhrodError, match="piezo tube"):
        fixed.step(voltage=(1.0, 0.0))


def test_a_failed_run_keeps_what_was_computed():
    d = small_scanner(
        solver={"max_iterations": 1, "rtol": 1e-16, "energy_rtol": 1e-16},
        voltage={"x": {"kind": "step", "at_s": 0.001, "after": 200.0}},
    )
    with pytest.raises(phrod.RunFailed) as info:
        phrod.run(d)
    partial = info.value.result
    assert partial.status == "failed"
    assert partial.trajectory["time_s"].shape[0] >= 1


def test_arrays_have_documented_dtypes_and_shapes():
    sim = phrod.Simulation.from_dict(small_scanner())
    sim.step(voltage=(5.0, 0.0))
    for a, shape in [
        (sim.tip, (3,)),
        (sim.tip_displacement, (3,)),
        (sim.tip_velocity, (3,)),
        (sim.piezo, (4,)),
        (sim.voltage, (2,)),
        (sim.state.x, (4 + 12 * 10,)),
        (sim.centerline, (12, 3)),
    ]:
        assert a.dtype == np.float64 and a.shape == shape
    assert set(sim.last_step) == {"iterations", "residual", "refreshed_jacobian", "balance_residual_j"}
    assert set(sim.sample()) >= {"time_s", "tip_x_m", "voltage_x_v"}
    m = phrod.modes(EXAMPLES / "fiber_release.toml", count=4)
    assert m["frequencies_hz"].shape == (4,) and m["frequencies_hz"].dtype == np.float64
    assert m["energy_shares"].shape == (4, 6)
    assert m["shapes"].shape == (4, m["s_m"].shape[0], 3)
    assert len(m["kinds"]) == 4
    b = phrod.bode(small_scanner(), 10.0, 2000.0, 25)
    for key in ["frequency_hz", "tip_x_magnitude_m_per_v", "piezo_y_phase_deg"]:
        assert b[key].shape == (25,) and b[key].dtype == np.float64
    s = phrod.statics(EXAMPLES / "paper" / "fig03_steel_release.toml")
    assert s["tip_rotation"].shape == (3, 3)
    assert s["centerline_m"].shape == (s["s_m"].shape[0], 3)
    r = phrod.run(EXAMPLES / "fiber_release.toml")
    assert r.shapes_m.shape == (11, r.shape_s_m.shape[0], 3)
    assert r.shape_times_s.shape == (11,)


def test_modes_and_bode_agree_with_beam_theory():
    """The first bending frequency of the fiber at 20 cells lies within 0.5 % of
    Euler-Bernoulli's 1.875^2/(2 pi) sqrt(EI / rho A L^4) (second-order convergence: the Rust
    tests check the order); the static tip gain of the response is the tube's k_f / K."""
    m = phrod.modes({"rod": {"preset": "paper_fiber"}}, count=2)
    assert m["frequencies_hz"][0] == pytest.approx(m["euler_bernoulli_first_hz"], rel=5e-3)
    assert "on_the_tube_hz" not in m, "a clamped fiber has no tube"
    # on the tube: the coupled frequencies as `phrod modes --json` gives them, the first a
    # little below the clamped fiber's (the tube's compliance)
    t = phrod.modes(small_scanner(), count=2)
    assert t["on_the_tube_hz"].shape == (2,)
    assert 0.99 * t["frequencies_hz"][0] < t["on_the_tube_hz"][0] < t["frequencies_hz"][0]
    b = phrod.bode(small_scanner(), 0.1, 1.0, 2)
    gain = (0.7557 / 200.0) / 27.5713e3
    assert b["piezo_x_magnitude_m_per_v"][0] == pytest.approx(gain, rel=1e-3)


def test_the_fourth_order_scheme_from_python():
    """``discretization.order = 4`` reaches Python: at 4 elements the fiber's first bending
    frequency lies within 0.01 % of Euler-Bernoulli's (the staggered grid at 20 cells: 0.1 %),
    a damped release on it keeps its ledger to 1e-9 of the energy moved, and the summary
    names the scheme."""
    fiber = {"rod": {"preset": "paper_fiber"}, "discretization": {"order": 4, "cells": 4}}
    m = phrod.modes(fiber, count=2)
    assert m["frequencies_hz"][0] == pytest.approx(m["euler_bernoulli_first_hz"], rel=1e-4)
    r = phrod.run(
        EXAMPLES / "fiber_release.toml",
        set={"discretization.order": 4, "discretization.cells": 4, "time.duration_s": 0.01},
    )
    assert r.summary["scheme"] == "mixed_p2"
    assert r.summary["energy"]["balance_max_rel_error"] < 1e-9
    with pytest.raises(phrod.PhrodError, match="field `order` must be 2"):
        phrod.modes({"rod": {"preset": "paper_fiber"}, "discretization": {"order": 3}})


def test_identify_from_numpy_arrays_recovers_the_tube_stiffness():
    truth = small_scanner(
        voltage={"x": {"kind": "step", "at_s": 0.001, "after": 200.0}},
    )
    truth["piezo"] = {"preset": "paper", "stiffness_n_per_m": [2.5e4, 2.5e4]}
    truth["output"] = {"record_every": 1, "shape_snapshots": 0}
    r = phrod.run(truth)
    data = {
        "time_s": r.trajectory["time_s"],
        "piezo_x_um": 1e6 * r.trajectory["piezo_x_m"],
    }
    model = dict(truth)
    model["piezo"] = {"preset": "paper"}
    report = phrod.identify(
        [{"name": "step", "scenario": model, "data": data}],
        [{"name": "piezo_stiffness_n_per_m", "initial": 27571.3, "lower": 1e3, "upper": 1e6}],
    )
    k = report["parameters"][0]["value"]
    assert k == pytest.approx(2.5e4, rel=1e-6)
    # the parameter's name is its scenario key; the older name is read as its alias, and the
    # dicts go through the config file's reader (a misspelt key is named)
    assert report["parameters"][0]["name"] == "piezo.stiffness_n_per_m"
    by_key = phrod.identify(
        [{"name": "step", "scenario": model, "data": data}],
        [{"key": "piezo.stiffness_n_per_m", "initial": 27571.3, "lower": 1e3, "upper": 1e6}],
    )
    assert by_key["parameters"][0]["value"] == k
    with pytest.raises(phrod.PhrodError, match="parameters\\[0\\].*initail"):
        phrod.identify(
            [{"name": "step", "scenario": model, "data": data}],
            [{"key": "piezo.stiffness_n_per_m", "initail": 27571.3, "lower": 1e3, "upper": 1e6}],
        )
    with pytest.raises(phrod.PhrodError, match="plain file name"):
        phrod.identify(
            [{"name": "../escaped", "scenario": model, "data": data}],
            [{"name": "piezo_stiffness_n_per_m", "initial": 27571.3, "lower": 1e3, "upper": 1e6}],
        )
    with pytest.raises(phrod.PhrodError, match="no parameter"):
        phrod.identify([{"name": "step", "scenario": model, "data": data}], [])


def test_the_gil_is_released_while_a_simulation_runs():
    sim = phrod.Simulation.from_dict(small_scanner(time={"duration_s": 1.0, "dt_s": 1e-5}))
    done = threading.Event()
    counter = 0

    def work():
        sim.run_until(0.3)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        counter += 1
    t.join()
    assert sim.steps == 30000
    # with the GIL held, this thread would not have run at all during the 30000 steps
    assert counter > 1000


def test_set_overrides_equal_the_edited_scenario():
    """`set` applies dotted-path overrides as `phrod run --set` does: the same run as the
    edited dict, and an unknown path is an error that names it."""
    base = small_scanner(voltage={"x": {"kind": "sine", "amplitude": 30.0, "frequency_hz": 300.0}})
    base["time"] = {"duration_s": 0.002, "dt_s": 1e-5}
    edited = json.loads(json.dumps(base))
    edited["rod"]["length_m"] = 0.025
    edited["voltage"]["x"]["amplitude"] = 45.0
    a = phrod.run(base, set={"rod.length_m": 0.025, "voltage.x.amplitude": 45.0})
    b = phrod.run(edited)
    np.testing.assert_array_equal(a.trajectory["tip_x_m"], b.trajectory["tip_x_m"])
    sim = phrod.Simulation.from_toml(EXAMPLES / "fiber_release.toml", set={"discretization.cells": 8})
    assert sim.centerline.shape == (10, 3)
    with pytest.raises(phrod.PhrodError, match="--set rod.colour"):
        phrod.run(EXAMPLES / "fiber_release.toml", set={"rod.colour": 1})
    # the analyses take it too: a fiber 4/3 as long has a first mode (3/4)^2 as high
    short = phrod.modes({"rod": {"preset": "paper_fiber"}}, count=1)["frequencies_hz"][0]
    long = phrod.modes({"rod": {"preset": "paper_fiber"}}, count=1, set={"rod.length_m": 0.04})
    assert long["frequencies_hz"][0] == pytest.approx(short * (0.03 / 0.04) ** 2, rel=1e-3)
    s = phrod.statics(EXAMPLES / "fiber_release.toml", set={"discretization.cells": 10})
    assert s["centerline_m"].shape == (12, 3)
    b = phrod.bode(small_scanner(), 1.0, 10.0, 3, set={"piezo.amplifier_gain": 20.0})
    b1 = phrod.bode(small_scanner(), 1.0, 10.0, 3)
    np.testing.assert_allclose(b["piezo_x_magnitude_m_per_v"], 20.0 * b1["piezo_x_magnitude_m_per_v"], rtol=1e-12)


def test_compensation_changes_the_voltage_at_the_tube_not_the_command():
    """With [compensation], `voltage` stays the command and `tube_voltage` carries the
    feedforward's correction (the slip elements' stop forces over k_f)."""
    scenario = {
        "rod": {"preset": "paper_fiber"},
        "discretization": {"cells": 4},
        "time": {"dt_s": 1e-4, "duration_s": 0.01},
        "piezo": {
            "preset": "paper",
            "hysteresis": {
                "stiffness_n_per_m": [5000.0, 5000.0],
                "threshold_n": [0.005, 0.01],
                "slip_time_s": 1e-3,
            },
        },
        "compensation": {},
    }
    sim = phrod.Simulation.from_dict(scenario)
    for _ in range(10):
        sim.step(voltage=(100.0, 0.0))
    assert np.allclose(sim.voltage, [100.0, 0.0])
    # (the paper's amplifier has gain 1: the command is the applied voltage)
    assert np.allclose(sim.commanded_voltage, [100.0, 0.0])
    kf = 0.7557 / 200.0
    aim = kf * 100.0 / 27571.3
    stops = sum(k * min(aim, f / k) for k, f in [(5000.0, 0.005), (5000.0, 0.01)])
    assert sim.tube_voltage[0] == pytest.approx(100.0 + stops / kf, rel=1e-12)
    assert sim.tube_voltage[1] == pytest.approx(0.0, abs=1e-12)


def test_the_version_is_the_crates():
    import pathlib
    import re

    cargo = (pathlib.Path(__file__).resolve().parents[3] / "Cargo.toml").read_text()
    version = re.search(r'^version = "([^"]+)"', cargo, re.M).group(1)
    assert phrod.__version__ == version
    assert "__version__" in phrod.__all__


def test_the_namespace_is_the_public_names_and_a_sweep_says_what_it_is():
    assert dir(phrod) == sorted(phrod.__all__)
    assert not {"np", "json", "Any", "Dict", "dataclass", "warnings"} & set(dir(phrod))
    for name in phrod.__all__:
        assert hasattr(phrod, name), name
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[3] / "examples" / "sweep" / "fig14_ktilde.toml"
    s = phrod.Sweep(path)
    text = repr(s)
    assert text.startswith("Sweep('") and f"{len(s)} points" in text, text
    assert all(c in text for c in s.parameter_columns), text


def test_bode_gives_the_command_lines_summary_and_the_complex_response(tmp_path):
    """``phrod.bode`` lists the modes ``bode.json`` lists (the first eight coupled ones, not
    every one the solver found), carries the rest of that file as ``summary``, and gives the
    complex response whose modulus and angle are the magnitude and phase."""
    b = phrod.bode(small_scanner(), 10.0, 3000.0, 60)
    assert len(b["coupled_modes_hz"]) == len(b["summary"]["coupled_modes_hz"]) <= 8
    assert list(b["coupled_modes_hz"]) == b["summary"]["coupled_modes_hz"]
    for key in ["piezo_static_gain_m_per_v", "tip_peak_hz", "tip_gain_at_peak"]:
        assert key in b["summary"]
    z = b["tip_x_response_m_per_v"]
    assert np.iscomplexobj(z) and z.shape == b["frequency_hz"].shape
    assert np.allclose(np.abs(z), b["tip_x_magnitude_m_per_v"], rtol=1e-12)
    assert np.allclose(np.degrees(np.angle(z * np.exp(-1j * np.radians(b["tip_x_phase_deg"])))), 0.0, atol=1e-9)
    scenario = tmp_path / "scanner.toml"
    scenario.write_text(
        '[rod]\npreset = "paper_fiber"\n[rod.damping]\nfirst_mode_damping_ratio = 0.005\n'
        '[discretization]\ncells = 10\n[time]\nduration_s = 0.02\ndt_s = 1e-5\n'
        '[piezo]\npreset = "paper"\n'
    )
    out = tmp_path / "bode"
    subprocess.run(
        [str(cli()), "bode", str(scenario), "--from", "10", "--to", "3000", "--points", "60", "-o", str(out), "-q"],
        check=True,
    )
    written = json.loads((out / "bode.json").read_text())
    assert written["coupled_modes_hz"] == pytest.approx(b["summary"]["coupled_modes_hz"], rel=1e-12)
    assert written["tip_peak_hz"] == pytest.approx(b["summary"]["tip_peak_hz"], rel=1e-12)


def test_the_documented_run_statuses_are_the_runs_own():
    """``RunResult.status``'s docstring names every status a run can end with, and no other."""
    doc = phrod.RunResult.__doc__
    line = next(l for l in doc.splitlines() if "status:" in l)
    block = doc[doc.index(line):].split("shape_times_s")[0]
    quoted = set(re.findall(r'"([a-z]+)"', block))
    assert quoted == set(phrod._phrod.RUN_STATUSES)


def test_the_commanded_voltage_is_before_the_amplifier():
    """`commanded_voltage` is what the program asked for; `voltage` after the amplifier's gain
    and saturation; `tube_voltage` at the electrodes (the same without [compensation])."""
    scenario = {
        "rod": {"preset": "paper_fiber"},
        "discretization": {"cells": 4},
        "time": {"dt_s": 1e-4, "duration_s": 0.01},
        "piezo": {"preset": "paper", "amplifier_gain": 20.0, "saturation_v": 100.0},
    }
    sim = phrod.Simulation.from_dict(scenario)
    sim.step(voltage=(2.0, -7.0))
    assert sim.commanded_voltage.tolist() == [2.0, -7.0]
    assert sim.voltage.tolist() == [40.0, -100.0]
    assert sim.tube_voltage.tolist() == [40.0, -100.0]
