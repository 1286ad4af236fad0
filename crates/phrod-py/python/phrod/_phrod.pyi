"""Type stubs of the extension module phrod._phrod (re-exported by phrod)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Scenario = Union[str, PathLike[str], Mapping[str, Any]]
_F64 = npt.NDArray[np.float64]

__version__: str
RUN_STATUSES: List[str]

class PhrodError(ValueError):
    """Bad input to phrod, or a computation that failed on it; the message names the field
    and the value."""

class State:
    """A checkpoint of a Simulation: restoring it continues the run bit for bit."""

    @property
    def x(self) -> _F64:
        """The state vector (tube states first on the piezo tube, then the rod's)."""
    @property
    def time(self) -> float:
        """Time of the checkpoint, s."""
    @property
    def steps(self) -> int:
        """Steps taken."""

class Simulation:
    """A stepping simulation of a scenario (fixed-clamp rod or fiber on the piezo tube).

    Inputs given to step() or set_inputs() replace the scenario's voltage signals or
    controller (voltage) or add to its loads (tip_force, piezo_force), and are held over every
    following step until set again or use_schedule() is called.
    """

    def __init__(self, scenario: _Scenario, set: Optional[Mapping[str, Any]] = None) -> None:
        """set: overrides by dotted key path, as `phrod run --set` applies them."""
    @staticmethod
    def from_toml(
        path: Union[str, PathLike[str]], set: Optional[Mapping[str, Any]] = None
    ) -> Simulation:
        """A simulation of the scenario file at path."""
    @staticmethod
    def from_dict(scenario: Mapping[str, Any], set: Optional[Mapping[str, Any]] = None) -> Simulation:
        """A simulation of a scenario given as a dict with the keys of a scenario file."""
    def step(
        self,
        voltage: Optional[Tuple[float, float]] = None,
        tip_force: Optional[Tuple[float, float, float]] = None,
        piezo_force: Optional[Tuple[float, float]] = None,
    ) -> None:
        """One step of dt. voltage: commanded (x, y), V (through the amplifier's gain and
        saturation); tip_force: global frame, N; piezo_force: on the tube, N."""
    def set_inputs(
        self,
        voltage: Optional[Tuple[float, float]] = None,
        tip_force: Optional[Tuple[float, float, float]] = None,
        piezo_force: Optional[Tuple[float, float]] = None,
    ) -> None:
        """Set inputs by name without stepping."""
    def use_schedule(self) -> None:
        """Hand every input back to the scenario's schedule."""
    def run_until(self, t: float) -> int:
        """Step to the step nearest t (s), with the GIL released; returns the steps taken."""
    @property
    def time(self) -> float:
        """Time, s."""
    @property
    def dt(self) -> float:
        """Time step, s."""
    @property
    def steps(self) -> int:
        """Steps taken."""
    @property
    def tip(self) -> _F64:
        """Tip position (3,), global frame, m."""
    @property
    def tip_displacement(self) -> _F64:
        """Tip displacement from rest (3,), m."""
    @property
    def tip_velocity(self) -> _F64:
        """Tip velocity (3,), global frame, m/s."""
    @property
    def piezo(self) -> Optional[_F64]:
        """Tube position and velocity (x, y, vx, vy) (4,), m and m/s; None on a fixed clamp."""
    @property
    def voltage(self) -> _F64:
        """Applied voltages over the last step (2,), V."""
    @property
    def energy(self) -> Dict[str, Any]:
        """stored, initial, dissipated, supplied, balance_error (J) and supplied_by_port."""
    @property
    def last_step(self) -> Dict[str, Any]:
        """iterations, residual, refreshed_jacobian, balance_residual_j of the last step."""
    @property
    def centerline(self) -> _F64:
        """Centerline points (clamp, nodes, tip) x 3, m."""
    @property
    def state(self) -> State:
        """A checkpoint (get); set a State to continue bit for bit, or a state vector."""
    @state.setter
    def state(self, value: Union[State, npt.ArrayLike]) -> None: ...
    def checkpoint(self) -> State: ...
    def restore(self, state: State) -> None: ...
    def sample(self) -> Dict[str, float]:
        """The current values in the columns of trajectory.csv."""

def run(
    scenario: _Scenario, set: Optional[Dict[str, Any]] = None, out: Optional[str] = None
) -> Dict[str, Any]: ...
def modes(
    scenario: _Scenario,
    count: int = 10,
    preloaded: bool = False,
    set: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]: ...
def statics(scenario: _Scenario, set: Optional[Dict[str, Any]] = None) -> Dict[str, Any]: ...
def bode(
    scenario: _Scenario,
    f_from: float = 1.0,
    f_to: float = 5000.0,
    points: int = 400,
    set: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]: ...
def identify(
    experiments: List[Dict[str, Any]],
    parameters: List[Dict[str, Any]],
    max_evaluations: Optional[int] = None,
    fd_step: Optional[float] = None,
) -> str: ...


class Sweep:
    def __init__(self, path: str) -> None: ...
    def __len__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def fingerprint(self) -> str: ...
    @property
    def parameter_columns(self) -> List[str]: ...
    @property
    def metric_columns(self) -> List[str]: ...
    def parameter_texts(self, index: int) -> List[str]: ...
    def evaluate_json(self, index: int) -> str: ...
    def results_csv(self, records: List[str]) -> str: ...

def linearize(
    scenario: Any, preloaded: bool = ..., set: Optional[Dict[str, Any]] = ...
) -> Dict[str, Any]: ...

def margins(
    scenario: Any,
    k_tilde: Optional[float] = ...,
    limit_range: Optional[Tuple[float, float]] = ...,
    set: Optional[Dict[str, Any]] = ...,
    uncertainty: bool = ...,
    region_points: int = ...,
) -> str: ...
