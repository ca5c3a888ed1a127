"""Type stubs of the private native module (see ``wakegait/__init__.py`` for the API)."""

from typing import Any, Dict, List, Optional, Sequence

class CaseError(ValueError):
    """Invalid input: the message names the field, the value and the allowed range."""

class SimulationError(RuntimeError):
    """A numerical failure (time step, element) or an I/O error."""

def run(source: str, kind: str, out: Optional[str] = None, progress: bool = False) -> List[Dict[str, Any]]: ...
def check(source: str, kind: str) -> List[str]: ...
def default_case() -> str: ...
def design_evaluation(
    source: str, kind: str, values_json: str, target_json: Optional[str] = None
) -> Dict[str, Any]: ...
def sweep_plan(source: str, kind: str, design_json: str) -> Dict[str, Any]: ...
def sweep_evaluate(
    source: str,
    kind: str,
    design_json: str,
    target_points: Sequence[Sequence[Sequence[float]]],
    target_gamma: Sequence[Sequence[float]],
    x: Sequence[float],
) -> Dict[str, Any]: ...
