"""Sweeps from Python: the points' parameters, one point's record, and a sweep mapped over a
Dask LocalCluster giving the results.csv that serial evaluation (and `phrod sweep`, when its
binary is built) gives, byte for byte."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest

import phrod

ROOT = pathlib.Path(__file__).resolve().parents[3]

BASE = """
[rod]
preset = "paper_fiber"
[discretization]
cells = 8
[piezo]
preset = "paper"
"""

SPEC = """
[sweep]
name = "py"
base = "base.toml"
task = "bode"
seed = 5
metrics = ["coupled_modes_hz[0]", "tip_gain_at_peak[0]"]
[sweep.bode]
from_hz = 100.0
to_hz = 5000.0
points = 50
[[axis]]
key = "rod.length_m"
values = [0.025, 0.03, -0.01]
[random]
samples = 2
[[random.draw]]
key = "rod.youngs_modulus_pa"
distribution = "lognormal"
median = 9e9
sigma = 0.05
"""


@pytest.fixture
def spec(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "spec.toml").write_text(SPEC)
    return tmp_path / "spec.toml"


def test_points_and_records(spec):
    s = phrod.Sweep(spec)
    assert len(s) == 6
    assert s.parameter_columns == ["rod.length_m", "rod.youngs_modulus_pa"]
    p0, p1 = s.parameters(0), s.parameters(1)
    assert p0["rod.length_m"] == 0.025 and p1["rod.length_m"] == 0.025
    assert p0["rod.youngs_modulus_pa"] != p1["rod.youngs_modulus_pa"]
    # the same draws for every length (common random numbers)
    assert s.parameters(2)["rod.youngs_modulus_pa"] == p0["rod.youngs_modulus_pa"]
    r = s.evaluate(0)
    assert r["status"] == "ok" and r["error"] is None
    f1 = r["metrics"]["coupled_modes_hz[0]"]
    assert 100.0 < f1 < 400.0
    bad = s.evaluate(4)
    assert bad["status"] == "invalid" and "length" in bad["error"]
    assert all(v is None for v in bad["metrics"].values())
    with pytest.raises(phrod.PhrodError, match="point index 6"):
        s.evaluate(6)


def test_bad_sweep_file_is_a_phrod_error(tmp_path):
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "spec.toml").write_text(SPEC.replace("sigma = 0.05", "sigma = -1.0"))
    with pytest.raises(phrod.PhrodError, match="sigma"):
        phrod.Sweep(tmp_path / "spec.toml")


def test_dask_sweep_equals_serial_and_the_command_line(spec, tmp_path):
    pytest.importorskip("dask.distributed")
    sys.path.insert(0, str(ROOT / "examples" / "cluster"))
    import dask_sweep

    text = dask_sweep.run(str(spec), tmp_path / "dask", workers=2)
    s = phrod.Sweep(spec)
    serial = s.results_csv([s.evaluate(i) for i in reversed(range(len(s)))])
    assert text == serial
    assert text.count("\n") == 1 + len(s)
    binary = ROOT / "target" / "release" / "phrod"
    if binary.exists():
        subprocess.run(
            [str(binary), "sweep", str(spec), "--out", str(tmp_path / "cli"), "--no-plots", "-q"],
            check=True,
        )
        assert (tmp_path / "cli" / "results.csv").read_text() == text


def test_results_are_columns_of_numpy_arrays_in_point_order(spec):
    """``Sweep.results`` gives results.csv's columns as arrays in point order, whatever the
    order of the records: ints for the index, floats for the numbers (NaN where the invalid
    point of rod.length_m = -0.01 has none), objects for status and error; ``to_pandas``
    the same as a DataFrame when pandas is installed."""
    s = phrod.Sweep(spec)
    records = [s.evaluate(i) for i in reversed(range(len(s)))]
    cols = s.results(records)
    assert list(cols) == ["index", "status", "error", *s.parameter_columns, *s.metric_columns, "wall_s"]
    assert cols["index"].tolist() == list(range(len(s)))
    assert cols["rod.length_m"].dtype == np.float64
    assert cols["rod.length_m"].tolist() == [0.025, 0.025, 0.03, 0.03, -0.01, -0.01]
    f1 = cols["coupled_modes_hz[0]"]
    ok = cols["status"] == "ok"
    assert ok.tolist() == [True, True, True, True, False, False]
    assert np.isfinite(f1[ok]).all() and np.isnan(f1[~ok]).all()
    assert f1[0] > f1[2], "a longer fiber swings slower"
    assert all(isinstance(e, str) and "length_m" in e for e in cols["error"][~ok])
    for i, r in enumerate(sorted(records, key=lambda r: r["index"])):
        if r["status"] == "ok":
            assert f1[i] == r["metrics"]["coupled_modes_hz[0]"]
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install pandas"):
            s.to_pandas(records)
    else:
        frame = s.to_pandas(records)
        assert frame.index.tolist() == list(range(len(s)))
        assert frame["coupled_modes_hz[0]"].iloc[0] == f1[0]
