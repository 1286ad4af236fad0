"""phrod: port-Hamiltonian Cosserat rods and piezo-driven optical fibers.

Simulate, analyse, identify and control the energy-based model of a slender elastic rod (the
3D Cosserat rod in port-Hamiltonian form, its structure-preserving discretization and an
implicit-midpoint integrator with an exact discrete energy balance), clamped or driven by a
two-axis piezo tube as in the scanning fiber endoscope of Perez Ayala, Wu, Rabenorosoa and
Le Gorrec, "Energy-based modeling and control of a piezo tube actuated optical fiber",
IEEE/ASME Trans. Mechatronics 28(1):385-395, 2023, doi:10.1109/TMECH.2022.3199566.

Scenarios are TOML files or dicts with the same keys (see docs/scenarios.md of the project).

    >>> import phrod
    >>> r = phrod.run("examples/fiber_release.toml")
    >>> r.trajectory["tip_dx_m"].max()
    >>> sim = phrod.Simulation.from_toml("examples/paper/fig05_release_60V.toml")
    >>> sim.step(voltage=(10.0, 0.0)); sim.tip

Bad input raises :class:`PhrodError` (a ``ValueError``) with a one-line message that names
the field and the value; a run whose step fails raises :class:`RunFailed` carrying the part
computed before the failure.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from ._phrod import PhrodError, Simulation, State
from ._phrod import Sweep as _Sweep
from ._phrod import bode as _bode
from ._phrod import identify as _identify
from ._phrod import linearize as _linearize
from ._phrod import margins as _margins
from ._phrod import modes as _modes
from ._phrod import __version__
from ._phrod import run as _run
from ._phrod import statics as _statics

__all__ = [
    "__version__",
    "ScenarioLike",
    "PhrodError",
    "RunFailed",
    "RunResult",
    "Simulation",
    "State",
    "StepWarning",
    "Sweep",
    "sweep_point",
    "bode",
    "identify",
    "linearize",
    "margins",
    "modes",
    "run",
    "statics",
]

ScenarioLike = Union[str, "PathLike[str]", Mapping[str, Any]]


@dataclass
class RunResult:
    """The outputs of a run, as ``phrod run`` writes them.

    Attributes:
        trajectory: column name (as in ``trajectory.csv``, units in the name) to a 1-D array.
        summary: the ``summary.json`` dict.
        status: "completed", "interrupted" (Ctrl-C) or "failed" ("stopped" only for a run an
            observer of the Rust API stopped).
        shape_times_s: times of the centerline snapshots, s.
        shape_s_m: arc length of the snapshot points, m.
        shapes_m: snapshots x points x 3 centerline positions, m.
    """

    trajectory: Dict[str, np.ndarray]
    summary: Dict[str, Any]
    status: str
    shape_times_s: np.ndarray
    shape_s_m: np.ndarray
    shapes_m: np.ndarray
    columns: List[str] = field(default_factory=list)

    def __repr__(self) -> str:
        n = len(next(iter(self.trajectory.values()), ()))
        return f"RunResult('{self.summary.get('name')}', {self.status}, {n} samples, {len(self.columns)} columns)"


class StepWarning(UserWarning):
    """A setting that makes a run's result unreliable (a time step too coarse for a mode or a
    drive); the same sentences are in ``summary["warnings"]``."""


class RunFailed(PhrodError):
    """A run whose step failed; ``.result`` holds what was computed before the failure."""

    def __init__(self, message: str, result: RunResult):
        super().__init__(message)
        self.result = result


def _plain(scenario: ScenarioLike) -> Any:
    return dict(scenario) if isinstance(scenario, Mapping) else scenario


def _plain_set(set: Optional[Mapping[str, Any]]) -> Optional[Dict[str, Any]]:
    return dict(set) if set is not None else None


def run(
    scenario: ScenarioLike,
    set: Optional[Mapping[str, Any]] = None,
    out: Optional[Union[str, PathLike]] = None,
) -> RunResult:
    """Run a scenario (a TOML path or a dict with its keys) to its end.

    ``set`` overrides keys by their dotted path, as ``phrod run --set`` does:
    ``phrod.run("fig14.toml", set={"control.k_tilde": 3000.0, "rod.length_m": 0.04})``.
    With ``out`` (a folder), the run's files are written there as ``phrod run --no-plots``
    writes them: ``trajectory.csv``, ``shapes.csv``, ``summary.json`` and an imaged frame's
    pictures. The GIL is released while it runs. Raises :class:`PhrodError` on bad input and
    :class:`RunFailed` (with the partial result) when a step fails.
    """
    raw = _run(_plain(scenario), _plain_set(set), None if out is None else str(out))
    result = RunResult(
        trajectory=raw["trajectory"],
        summary=json.loads(raw["summary_json"]),
        status=raw["status"],
        shape_times_s=raw["shape_times_s"],
        shape_s_m=raw["shape_s_m"],
        shapes_m=raw["shapes_m"],
        columns=list(raw["columns"]),
    )
    for w in result.summary.get("warnings", []):
        warnings.warn(w, StepWarning, stacklevel=2)
    if raw["status"] == "failed":
        raise RunFailed(raw["message"], result)
    return result


def modes(
    scenario: ScenarioLike,
    count: int = 10,
    preloaded: bool = False,
    set: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """Modes of the linearized rod on a fixed clamp.

    Returns a dict: ``frequencies_hz`` and ``damping_ratios`` (arrays, one per mode),
    ``kinds`` (list of str), ``energy_shares`` (modes x 6: shear 1, shear 2, extension,
    bending 1, bending 2, torsion), ``s_m`` (points) and ``shapes`` (modes x points x 3,
    normalized to a largest component of 1), ``euler_bernoulli_first_hz``.
    """
    return _modes(_plain(scenario), count, preloaded, _plain_set(set))


def statics(scenario: ScenarioLike, set: Optional[Mapping[str, Any]] = None) -> Dict[str, Any]:
    """The large-deflection static equilibrium under the scenario's ``[initial]`` loads.

    Returns a dict with ``tip_position_m``, ``tip_displacement_m`` (3,), ``tip_rotation``
    (3 x 3), ``s_m`` and ``centerline_m`` (points x 3), and the loads that hold it.
    """
    return _statics(_plain(scenario), _plain_set(set))


def bode(
    scenario: ScenarioLike,
    f_from: float = 1.0,
    f_to: float = 5000.0,
    points: int = 400,
    set: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """Frequency response of the piezo-driven fiber per commanded volt, linearized at rest.

    Returns ``frequency_hz`` and, for each voltage axis a in (x, y),
    ``tip_{a}_magnitude_m_per_v``, ``tip_{a}_phase_deg``, ``piezo_{a}_magnitude_m_per_v``,
    ``piezo_{a}_phase_deg``, the complex responses ``tip_{a}_response_m_per_v`` and
    ``piezo_{a}_response_m_per_v`` (magnitude times exp(i phase)), and ``summary``: the dict
    ``phrod bode`` writes to ``bode.json`` (the first coupled modes, the tube's gain,
    frequency and damping, the tip's peak per axis). ``coupled_modes_hz`` and
    ``coupled_damping_ratios`` are the summary's, the modes ``bode.json`` lists.
    """
    d = _bode(_plain(scenario), f_from, f_to, points, _plain_set(set))
    d["summary"] = json.loads(d.pop("summary_json"))
    for what in ("tip", "piezo"):
        for a in ("x", "y"):
            mag = d[f"{what}_{a}_magnitude_m_per_v"]
            phase = np.deg2rad(d[f"{what}_{a}_phase_deg"])
            d[f"{what}_{a}_response_m_per_v"] = mag * np.exp(1j * phase)
    return d


def identify(
    experiments: Sequence[Mapping[str, Any]],
    parameters: Sequence[Mapping[str, Any]],
    max_evaluations: Optional[int] = None,
    fd_step: Optional[float] = None,
) -> Dict[str, Any]:
    """Fit parameters to measured data (Levenberg-Marquardt), as ``phrod identify`` does.

    Args:
        experiments: dicts with ``name`` (a plain file name), ``scenario`` (path or dict),
            ``data`` (a CSV path, or a dict of arrays: ``time_s`` and signals such as
            ``tip_x_um``, ``piezo_x_m``) and optional ``role`` ("identification" or
            "validation").
        parameters: dicts with the keys of a config's ``[[parameter]]`` (read by the same
            reader): ``key``, the scenario key fitted (e.g. ``"piezo.stiffness_n_per_m"``;
            the older names such as ``"piezo_stiffness_n_per_m"`` are read too, also as
            ``name``), ``initial``, ``lower``, ``upper`` and optional ``scale`` ("log" or
            "linear"). The report names each parameter by its key.
        max_evaluations: residual evaluations allowed (default 100).
        fd_step: forward-difference step in the scaled parameters (default 1e-5).

    Returns the report dict: ``parameters`` (value, std_error, identifiable, ...),
    ``correlation``, ``experiments`` (fit percent per signal), ``termination``, ``cost``,
    ``toml_fragment``.
    """

    def plain(e: Mapping[str, Any]) -> Dict[str, Any]:
        d = dict(e)
        if isinstance(d.get("scenario"), Mapping):
            d["scenario"] = dict(d["scenario"])
        data = d.get("data")
        if isinstance(data, Mapping):
            d["data"] = {k: np.asarray(v, dtype=float).tolist() for k, v in data.items()}
        return d

    report = _identify(
        [plain(e) for e in experiments],
        [dict(p) for p in parameters],
        max_evaluations,
        fd_step,
    )
    return json.loads(report)


def linearize(
    scenario: ScenarioLike, preloaded: bool = False, set: Optional[Mapping[str, Any]] = None
) -> Dict[str, Any]:
    """The plant linearized about rest (or, ``preloaded``, a rod's static equilibrium):
    ``J, R, Q, G`` of ``dx/dt = (J - R) Q x + G u``, ``y = G^T Q x`` (Q the diagonal, a
    vector) and ``A, B, C, D`` from the commanded voltages (or the tip force of a rod alone)
    to the tip and tube positions, with ``state_names``/``state_units``, ``ph_input_*``,
    ``input_*``, ``output_*`` and the ``structure`` check (skew error of J, smallest over
    largest eigenvalue of R)."""
    return _linearize(_plain(scenario), preloaded, _plain_set(set))


def margins(
    scenario: ScenarioLike,
    k_tilde: Optional[float] = None,
    limit_range: Optional[Sequence[float]] = None,
    set: Optional[Mapping[str, Any]] = None,
    uncertainty: bool = False,
    region_points: int = 0,
) -> Dict[str, Any]:
    """The sampled control loop linearized (see docs/linear.md) at K~ = ``k_tilde`` N/m (the
    scenario's by default): ``loop`` with ``spectral_radius``, ``stable``,
    ``dominant_eigenvalues`` and per axis the gain and phase margins and the sensitivity peak,
    and with ``limit_range = (lo, hi)`` (N/m) ``stability_limit_k_tilde_n_per_m``.

    With ``uncertainty=True``, the design check of ``phrod margins --uncertainty`` over the
    scenario's ``[control.uncertainty]`` (docs/scenarios.md): ``uncertainty["report"]`` with
    every point's ``spectral_radius`` and ``stable``, the index of the ``worst`` and the
    ``stable_fraction``; with ``region_points = n`` also ``uncertainty["stable_region"]``, the
    spectral radius on an n x n grid of stiffness and force-factor errors."""
    rng = None if limit_range is None else (float(limit_range[0]), float(limit_range[1]))
    return json.loads(
        _margins(
            _plain(scenario),
            k_tilde,
            rng,
            _plain_set(set),
            bool(uncertainty),
            int(region_points),
        )
    )


class Sweep:
    """A sweep file (see docs/sweep.md): its points and the evaluation of one of them.

    ``phrod sweep`` runs every point on the threads of one machine or the shards of a job
    array; this class lets any Python scheduler (Dask, Ray, a process pool) do the same:
    map :func:`sweep_point` over ``range(len(sweep))`` and join the records with
    :meth:`results_csv`, which writes the bytes ``phrod sweep`` would.

        >>> s = phrod.Sweep("examples/sweep/length_f1.toml")
        >>> len(s), s.parameter_columns, s.metric_columns
        >>> rec = s.evaluate(0)        # {"index", "status", "error", "metrics", "wall_s", ...}
    """

    def __init__(self, path: Union[str, "PathLike[str]"]):
        self.path = str(path)
        self._inner = _Sweep(self.path)

    def __len__(self) -> int:
        return len(self._inner)

    def __repr__(self) -> str:
        return (f"Sweep('{self.name}', {len(self)} points, parameters {self.parameter_columns}, "
                f"metrics {self.metric_columns})")

    def __reduce__(self):
        # a Sweep travels to other processes as its path
        return (Sweep, (self.path,))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def fingerprint(self) -> str:
        """Hash of the sweep file and its base scenario."""
        return self._inner.fingerprint

    @property
    def parameter_columns(self) -> List[str]:
        return list(self._inner.parameter_columns)

    @property
    def metric_columns(self) -> List[str]:
        return list(self._inner.metric_columns)

    def parameters(self, index: int) -> Dict[str, Any]:
        """The parameter values of point ``index`` by column name (numbers, or lists)."""
        texts = self._inner.parameter_texts(index)
        return {c: _from_cell(t) for c, t in zip(self.parameter_columns, texts)}

    def evaluate(self, index: int) -> Dict[str, Any]:
        """Run point ``index``: a record with index, status ("ok", "failed", "invalid"),
        error, metrics (a dict by column name), wall_s and parameters."""
        record = json.loads(self._inner.evaluate_json(index))
        record["metrics"] = dict(zip(self.metric_columns, record["metrics"]))
        record["parameters"] = self.parameters(index)
        return record

    def results_csv(self, records: Sequence[Mapping[str, Any]]) -> str:
        """The text of ``results.csv`` for ``records`` (from :meth:`evaluate`, any order)."""
        plain = []
        for r in records:
            metrics = r["metrics"]
            if isinstance(metrics, Mapping):
                metrics = [metrics[c] for c in self.metric_columns]
            plain.append(
                json.dumps(
                    {
                        "index": r["index"],
                        "status": r["status"],
                        "error": r.get("error"),
                        "metrics": list(metrics),
                        "wall_s": r.get("wall_s", 0.0),
                    }
                )
            )
        return self._inner.results_csv(plain)


    def results(self, records: Sequence[Mapping[str, Any]]) -> Dict[str, np.ndarray]:
        """The ``records`` (from :meth:`evaluate`, any order) as columns in point order, as
        ``results.csv`` holds them: ``index`` (ints), ``status`` and ``error`` (str, None
        where a point has no error), each parameter column and each metric column (floats,
        NaN where a point has no value; a parameter that is a list is a 2-D array), ``wall_s``.
        """
        rows = sorted(records, key=lambda r: r["index"])
        columns: Dict[str, np.ndarray] = {
            "index": np.array([r["index"] for r in rows], dtype=np.int64),
            "status": np.array([r["status"] for r in rows], dtype=object),
            "error": np.array([r.get("error") for r in rows], dtype=object),
        }
        for c in self.parameter_columns:
            columns[c] = _column([self.parameters(r["index"])[c] for r in rows])
        for i, c in enumerate(self.metric_columns):
            columns[c] = _column([_metric(r["metrics"], c, i) for r in rows])
        columns["wall_s"] = _column([r.get("wall_s") for r in rows])
        return columns

    def to_pandas(self, records: Sequence[Mapping[str, Any]]) -> Any:
        """:meth:`results` as a pandas DataFrame indexed by point (needs pandas; a list
        parameter is one column of lists)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Sweep.to_pandas needs pandas: pip install pandas") from e
        cols = self.results(records)
        frame = {k: (list(v) if v.ndim > 1 else v) for k, v in cols.items() if k != "index"}
        return pandas.DataFrame(frame, index=pandas.Index(cols["index"], name="index"))


def _metric(metrics: Any, column: str, i: int) -> Any:
    return metrics[column] if isinstance(metrics, Mapping) else metrics[i]


def _column(values: Sequence[Any]) -> np.ndarray:
    """Numbers (None as NaN) as floats, equal-length lists of numbers as a 2-D float array,
    anything else as objects."""
    def number(v: Any) -> bool:
        return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))

    if all(number(v) for v in values):
        return np.array([np.nan if v is None else float(v) for v in values], dtype=float)
    if values and all(isinstance(v, list) and all(number(x) for x in v) for v in values):
        if len({len(v) for v in values}) == 1:
            return np.array([[np.nan if x is None else x for x in v] for v in values], dtype=float)
    out = np.empty(len(values), dtype=object)  # one entry per point, lists kept whole
    for i, v in enumerate(values):
        out[i] = v
    return out


def _from_cell(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


_SWEEPS: Dict[str, Sweep] = {}


def sweep_point(spec: Union[str, "PathLike[str]"], index: int) -> Dict[str, Any]:
    """Evaluate point ``index`` of the sweep file ``spec`` (the file read once per process):
    a plain function to map over a cluster, e.g. ``client.map(sweep_point, [spec] * n,
    range(n))`` with Dask."""
    key = str(spec)
    if key not in _SWEEPS:
        _SWEEPS[key] = Sweep(key)
    return _SWEEPS[key].evaluate(index)


def __dir__() -> List[str]:
    """The package's public names only (``dir(phrod)``, tab completion): not the modules and
    typing names it uses inside."""
    return sorted(__all__)
