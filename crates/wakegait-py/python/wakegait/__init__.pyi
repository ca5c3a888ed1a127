"""Type stubs of the ``wakegait`` package (units: SI, ``_deg`` = degrees)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

from ._native import CaseError as CaseError, SimulationError as SimulationError

Case = Union[str, os.PathLike[str], Mapping[str, Any]]
Target = Union[None, str, Mapping[str, Any]]


class RunResult(TypedDict):
    name: str
    time: npt.NDArray[np.float64]              # (steps + 1,) [s]
    forces: npt.NDArray[np.float64]            # (steps + 1, 9) forces.csv [s, N, N·m]
    forces_columns: List[str]                  # t, fx, fy, fz, mx, my, mz, lift, thrust
    circulation: npt.NDArray[np.float64]       # (steps + 1, n) Γ [m²/s]
    lift_coefficient: npt.NDArray[np.float64]  # (steps + 1, n) [-]
    s: npt.NDArray[np.float64]                 # (n,) station [m]
    kinematics: npt.NDArray[np.float64]        # (steps + 1, k) kinematics.csv [s, deg, m]
    kinematics_columns: List[str]              # t, phase_deg, humerus_deg, ..., tip_x, ...
    wake_points: Optional[npt.NDArray[np.float64]]  # (rows, cols, 3) [m]
    wake_gamma: Optional[npt.NDArray[np.float64]]   # (rows, cols) ring Γ [m²/s], NaN = none
    summary: Dict[str, Any]                    # the summary.json entry

class Evaluation(TypedDict):
    x: List[float]        # design values in canonical order, interface units
    cost_m2: float        # J [m²] (inf if infeasible or failed)
    rms_m: float          # √J [m]
    status: str           # "ok" | "infeasible" | "failed"
    reason: str

class SweepEvaluation(Evaluation):
    index: int
    wall_time_s: float

class SweepResult(TypedDict):
    names: List[str]
    points: List[List[float]]
    evaluations: List[SweepEvaluation]
    best: Optional[SweepEvaluation]
    wall_time_s: float

def default_case() -> str: ...
def check(case: Case) -> List[str]: ...
def run(
    case: Optional[Case] = None,
    out: Optional[Union[str, os.PathLike[str]]] = None,
    progress: bool = False,
) -> List[RunResult]: ...
def design_cost(case: Case, target: Target = None, variables: Optional[Mapping[str, float]] = None) -> float: ...
def evaluate_design(
    case: Case, target: Target = None, variables: Optional[Mapping[str, float]] = None
) -> Evaluation: ...
def sweep(
    case: Case,
    variables: Mapping[str, Sequence[float]],
    grid: Union[int, Mapping[str, int]],
    target: Target = None,
    backend: str = "process",
    workers: Optional[int] = None,
) -> SweepResult: ...
