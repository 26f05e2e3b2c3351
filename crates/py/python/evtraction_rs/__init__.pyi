"""Type stubs of evtraction_rs (the native module ``evtraction_rs._native``, re-exported)."""

import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
SCENARIOS: Tuple[str, ...]

ConfigSource = Union[None, Dict[str, Any], str, "os.PathLike[str]"]

class EvtractionError(Exception):
    """Base class of every error raised by evtraction_rs."""

class ConfigError(EvtractionError, ValueError):
    """Invalid configuration; ``field`` is the dotted field name, or None."""

    field: Optional[str]

class UnknownScenarioError(EvtractionError, ValueError):
    """The scenario name is not in ``SCENARIOS``."""

    scenario: str

class DivergenceError(EvtractionError, RuntimeError):
    """The simulation diverged at simulated time ``t_s`` [s], control step ``step``."""

    t_s: float
    step: int
    detail: str

class OutputError(EvtractionError, OSError):
    """Writing an output file failed."""

class InternalError(EvtractionError, RuntimeError):
    """A Rust panic caught at the binding boundary (a bug)."""

class Result:
    """The outcome of one scenario run."""

    @property
    def scenario(self) -> str: ...
    @property
    def metrics(self) -> Dict[str, Any]: ...
    @property
    def trace(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    @property
    def units(self) -> Dict[str, str]: ...
    @property
    def topics(self) -> Dict[str, str]: ...
    @property
    def log_time_ns(self) -> npt.NDArray[np.uint64]: ...
    @property
    def digest(self) -> str: ...
    @property
    def rows_total(self) -> int: ...
    def __len__(self) -> int: ...
    def to_mcap(self, path: Union[str, "os.PathLike[str]"]) -> None: ...
    def to_csv(self, path: Union[str, "os.PathLike[str]"]) -> None: ...
    def to_json(self, path: Union[str, "os.PathLike[str]"]) -> None: ...
    def save(self, directory: Union[str, "os.PathLike[str]"]) -> None: ...

class Simulation:
    """Test 1 stepped from Python; ``step()`` is one control period."""

    def __init__(self, config: ConfigSource = None, **overrides: Any) -> None: ...
    def step(self, n: int = 1) -> None: ...
    def run_to_end(self) -> None: ...
    def state(self) -> npt.NDArray[np.float64]:
        """``[psi_d [Wb], psi_q [Wb], speed_mech [rad/s], theta_mech [rad]]``."""
    @property
    def time(self) -> float: ...
    @property
    def step_index(self) -> int: ...
    @property
    def steps_total(self) -> int: ...
    @property
    def control_period(self) -> float: ...
    @property
    def config(self) -> str: ...
    @property
    def units(self) -> Dict[str, str]: ...
    @property
    def digest(self) -> str: ...
    def set_speed_ref(self, speed_mech: Optional[float]) -> None: ...
    def set_load_torque(self, torque_nm: Optional[float]) -> None: ...
    def metrics(self) -> Dict[str, Any]: ...
    def trace(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def result(self) -> Result: ...

def run(scenario: str, config: ConfigSource = None, *, dtnc_weights: Optional[str] = None, **overrides: Any) -> Result: ...
def dtnc_dataset(
    config: ConfigSource = None, *, max_per_cell: int = 2000, **overrides: Any
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def train_dtnc(
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    *,
    encoding: str = "raw",
    epochs: int = 1000,
    seed: int = 1,
    mu_init: float = 1e-3,
    max_fail: int = 6,
    torque_band_nm: float = 0.5,
    flux_band_wb: float = 0.002,
) -> Tuple[str, Dict[str, Any]]: ...
def load_dtnc_weights(
    layers: List[Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]],
    *,
    torque_band_nm: float = 0.5,
    flux_band_wb: float = 0.002,
) -> str: ...
def config(scenario: str, config: ConfigSource = None, **overrides: Any) -> str: ...
def scenarios() -> List[str]: ...
