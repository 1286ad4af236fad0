"""The linearized plant as other tools read it: `phrod linearize`'s .npz and .mat reloaded
with numpy and scipy, J skew, R positive semi-definite, Q positive, and the Bode plot of
(A, B, C, D) equal to `phrod.bode`."""

import pathlib
import subprocess

import numpy as np
import pytest

import phrod

ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENARIO = {
    "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.01}},
    "discretization": {"cells": 8},
    "piezo": {"preset": "paper", "amplifier_gain": 20.0},
}


def bode_of(A, B, C, f):
    n = A.shape[0]
    return np.array(
        [np.abs(C @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - A, B)) for fk in f]
    )


def check_structure(J, R, Q):
    s = np.sqrt(Q)
    Js, Rs = s[:, None] * J * s[None, :], s[:, None] * R * s[None, :]
    assert np.abs(Js + Js.T).max() <= 1e-14 * np.abs(Js).max()
    w = np.linalg.eigvalsh(0.5 * (Rs + Rs.T))
    assert w.min() >= -1e-12 * w.max() and w.max() > 0
    assert Q.min() > 0


def test_linearize_from_python_matches_bode():
    lin = phrod.linearize(SCENARIO)
    n = len(lin["state_names"])
    assert lin["A"].shape == (n, n) and lin["B"].shape == (n, 2) and lin["C"].shape == (4, n)
    assert lin["output_names"] == ["tip_x", "tip_y", "tube_x", "tube_y"]
    assert lin["state_units"][:2] == ["m", "kg m/s"]
    check_structure(lin["J"], lin["R"], lin["Q"])
    np.testing.assert_allclose((lin["J"] - lin["R"]) * lin["Q"][None, :], lin["A"], atol=1e-12 * np.abs(lin["A"]).max())
    b = phrod.bode(SCENARIO, f_from=10.0, f_to=3000.0, points=9)
    g = bode_of(lin["A"], lin["B"], lin["C"], b["frequency_hz"])
    np.testing.assert_allclose(g[:, 0, 0], b["tip_x_magnitude_m_per_v"], rtol=1e-8)
    np.testing.assert_allclose(g[:, 2, 0], b["piezo_x_magnitude_m_per_v"], rtol=1e-8)
    np.testing.assert_allclose(g[:, 1, 1], b["tip_y_magnitude_m_per_v"], rtol=1e-8)


def test_the_command_lines_npz_and_mat_reload(tmp_path):
    binary = ROOT / "target" / "release" / "phrod"
    if not binary.exists():
        pytest.skip("the phrod binary is not built (cargo build --release)")
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        '[rod]\npreset = "paper_fiber"\n[rod.damping]\nfirst_mode_damping_ratio = 0.01\n'
        '[discretization]\ncells = 8\n[piezo]\npreset = "paper"\namplifier_gain = 20.0\n'
    )
    subprocess.run([str(binary), "linearize", str(scenario), "--out", str(tmp_path / "o"), "-q"], check=True)
    z = np.load(tmp_path / "o" / "linearization.npz")
    Q = z["Q"][:, 0]
    check_structure(z["J"], z["R"], Q)
    assert list(z["output_names"]) == ["tip_x", "tip_y", "tube_x", "tube_y"]
    scipy_io = pytest.importorskip("scipy.io")
    m = scipy_io.loadmat(tmp_path / "o" / "linearization.mat")
    for key in "JRQGABCD":
        np.testing.assert_array_equal(m[key], z[key])
    assert [s.strip() for s in m["state_names"]][:5] == ["tube_p1", "tube_m1", "tube_p2", "tube_m2", "v1_1"]
    assert [s.strip() for s in m["input_names"]] == ["commanded_voltage_x", "commanded_voltage_y"]
    py = phrod.linearize(SCENARIO)
    np.testing.assert_array_equal(py["A"], z["A"])


def test_margins_from_python():
    loop = dict(SCENARIO)
    loop["piezo"] = {"preset": "paper"}
    loop["time"] = {"dt_s": 1e-4, "duration_s": 0.1}
    loop["control"] = {"law": "idapbc", "k_tilde": 2.0, "b_tilde_n_s_per_m": 1.0, "rate_hz": 10000}
    m = phrod.margins(loop, limit_range=(1.0, 100.0))
    assert m["loop"]["stable"] is True
    gm = m["loop"]["axes"][0]["gain_margin_db"]
    # the margin is 8.7 K~/K dB: 1e-4 of it is 7e-9 of the loop gain itself
    assert abs(gm / (-20 * np.log10(1 - 2.0 / 27571.3)) - 1) < 1e-4
    limit = m["stability_limit_k_tilde_n_per_m"]
    assert 5.0 < limit < 50.0
    assert phrod.margins(loop, k_tilde=0.9 * limit)["loop"]["stable"] is True
    assert phrod.margins(loop, k_tilde=1.1 * limit)["loop"]["stable"] is False
    with pytest.raises(phrod.PhrodError, match="control"):
        phrod.margins(SCENARIO)


def test_design_check_from_python():
    """phrod.margins(..., uncertainty=True) gives the design check of `phrod margins
    --uncertainty`: the paper's law fails at the corner where the model's spring is the larger
    (plant K low, k_f high), the integral law holds over the whole box, and the stable region
    grid has the asked size with the nominal cell stable."""
    loop = dict(SCENARIO)
    loop["piezo"] = {"preset": "paper"}
    loop["time"] = {"dt_s": 1e-4, "duration_s": 0.1}
    box = {"stiffness": 0.05, "force_factor": [-0.05, 0.05], "random_points": 4}
    results = {}
    for law in ["idapbc", "integral"]:
        loop["control"] = {"law": law, "k_tilde": 2.0, "b_tilde_n_s_per_m": 1.0, "uncertainty": box}
        u = phrod.margins(loop, uncertainty=True, region_points=3)["uncertainty"]
        report = u["report"]
        assert len(report["points"]) == 1 + 4 + 4
        assert report["points"][0]["point"]["kind"] == "nominal"
        assert "gain_margin_db" in report["points"][0] and "worst_phase_margin_deg" in report
        region = u["stable_region"]["spectral_radius"]
        assert len(region) == 3 and all(len(row) == 3 for row in region)
        assert region[1][1] < 1.0
        results[law] = report
    worst = results["idapbc"]["points"][results["idapbc"]["worst"]]
    assert worst["stable"] is False
    assert dict(worst["point"]["deviations"]) == {"stiffness": -0.05, "force_factor": 0.05}
    assert results["integral"]["robustly_stable"] is True
    with pytest.raises(phrod.PhrodError, match="control.uncertainty"):
        loop["control"].pop("uncertainty")
        phrod.margins(loop, uncertainty=True)


def test_output_regulation_from_python():
    """The output regulator from Python: the 50 Hz circle (10 cells) tracked within 1 % in
    amplitude and 1 degree in phase, against IDA-PBC's miss; its linearized loop, from
    phrod.margins, is stable with one eigenvalue pair per axis at 50 Hz (the internal model)."""
    circle = ROOT / "examples" / "regulation" / "circle_50hz.toml"
    cells = {"discretization.cells": 10}
    r = phrod.run(circle, set=cells)
    for axis in r.summary["control"]["periodic"]:
        (f,) = axis["frequencies"]
        assert f["frequency_hz"] == 50.0
        assert abs(f["amplitude_error_percent"]) < 1.0 and abs(f["phase_error_deg"]) < 1.0
    m = phrod.margins(circle, set=cells)
    assert m["loop"]["stable"] is True
    period = m["loop"]["period_s"]
    z = np.array([complex(a, b) for a, b in m["loop"]["dominant_eigenvalues"]])
    hz = np.angle(z) / (2 * np.pi * period)
    assert np.sum(np.abs(hz - 50.0) < 0.5) >= 2
    with pytest.raises(phrod.PhrodError, match="regulator_stiffness"):
        phrod.run(circle, set={"control.law": "idapbc"})


def test_reduced_model_from_python():
    """[model] kind = "reduced" from Python: 0.5 s of the paper's spiral on 3 modes per plane
    follows the full nonlinear model's tip to 1e-5 of its motion, and the summary names the
    model."""
    spiral = ROOT / "examples" / "paper" / "fig13_spiral.toml"
    short = {"time.duration_s": 0.5, "output.record_every": 10}
    full = phrod.run(spiral, set=short)
    red = phrod.run(spiral, set={**short, "model.kind": "reduced", "model.modes": 3})
    assert red.summary["model"] == {"kind": "reduced", "modes_per_plane": 3}
    assert full.summary["model"] == {"kind": "full"}
    a = np.stack([full.trajectory["tip_x_m"], full.trajectory["tip_y_m"]], axis=1)
    b = np.stack([red.trajectory["tip_x_m"], red.trajectory["tip_y_m"]], axis=1)
    motion = np.sqrt(np.mean(np.sum((a - a[0]) ** 2, axis=1)))
    assert np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))) < 1e-5 * motion
    with pytest.raises(phrod.PhrodError, match="model.modes"):
        phrod.run(spiral, set={"model.kind": "reduced", "model.modes": 0})
