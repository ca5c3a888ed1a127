"""wakegait from Python: simulate cases, evaluate designs and sweep design grids.

Wake-based gait design for bat-inspired flapping robots (unsteady lifting line with Wagner's
function, vortex-ring wake; see the project's README and DESIGN.md). Every function calls the
same Rust code as the ``wakegait`` command line, so the numbers are the CLI's numbers.

Units are SI (s, m, N, N·m, m²/s) except names ending in ``_deg`` (degrees).

A *case* is one of:

- a TOML string (the case-file format, ``wakegait.default_case()`` shows every key),
- a ``dict`` with the same structure (``{"gait": {"frequency": 2.0}, ...}``),
- a path (``str`` or ``os.PathLike``) to a case file; relative paths inside it (design
  targets) resolve against its folder.

Invalid input raises :class:`CaseError` (a ``ValueError``) whose message names the field, the
value and the allowed range, as the CLI does. Numerical failures raise :class:`SimulationError`
(a ``RuntimeError``).

Simulations run with the GIL released, so threads can run cases concurrently.
"""

from __future__ import annotations

import json
import os
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from . import _native
from ._native import CaseError, SimulationError

__all__ = [
    "CaseError",
    "SimulationError",
    "check",
    "default_case",
    "design_cost",
    "run",
    "sweep",
    "evaluate_design",
]

Case = Union[str, "os.PathLike[str]", Mapping[str, Any]]

def _source(case: Case) -> "tuple[str, str]":
    """(source, kind) for the native layer."""
    if isinstance(case, Mapping):
        return json.dumps(case), "json"
    if isinstance(case, os.PathLike):
        return os.fspath(case), "path"
    if isinstance(case, str):
        # A string naming an existing file is a path; anything else is TOML text.
        if "\n" not in case and "=" not in case and os.path.isfile(case):
            return case, "path"
        return case, "text"
    raise CaseError(
        f"case = {type(case).__name__}: allowed a TOML string, a dict or a path to a case file"
    )


def default_case() -> str:
    """The built-in case file (TOML, commented): the paper comparison of three wings."""
    return _native.default_case()


def check(case: Case) -> List[str]:
    """Validate ``case`` (and its ``[design]`` section) without running it.

    Returns one line per case, as ``wakegait check`` prints; raises :class:`CaseError`.
    """
    return _native.check(*_source(case))


def run(
    case: Optional[Case] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    progress: bool = False,
) -> List[Dict[str, Any]]:
    """Simulate every case of ``case`` (default: the built-in paper comparison).

    Returns one dict per case:

    - ``name``: the case name;
    - ``time``: ``(steps + 1,)`` [s], t = 0 included;
    - ``forces``: ``(steps + 1, columns)``, the ``forces.csv`` table, columns named in
      ``forces_columns`` (``t, fx, fy, fz, mx, my, mz, lift, thrust``: s, N, N·m, inertial
      frame, moments about the body origin, lift = fz, thrust = fx);
    - ``circulation``: ``(steps + 1, n)`` bound circulation Γ per element [m²/s];
    - ``lift_coefficient``: ``(steps + 1, n)`` circulatory C_L per element [-];
    - ``s``: ``(n,)`` arc-length station of each element [m] (right tip < 0 < left tip);
    - ``kinematics``: ``(steps + 1, columns)``, the ``kinematics.csv`` table, columns named in
      ``kinematics_columns`` (``t`` [s], left-wing angles ``*_deg``, the left tip
      ``tip_x, tip_y, tip_z`` [m] in the body frame, ``right_*_deg``);
    - ``wake_points``: W, the wake of the last cycle, ``(rows, cols, 3)`` [m] relative to the
      body origin at the end (row = shedding step, oldest first; col = span station), or
      ``None`` without a wake;
    - ``wake_gamma``: ``(rows, cols)`` circulation of the ring behind each point [m²/s]
      (NaN in the last column, where there is no ring);
    - ``summary``: the case's ``summary.json`` entry (a dict).

    The tables hold the exact values (the CSV files round them); a column the CLI adds later
    appears here with its printed value. Nothing is written unless ``out`` is given: then the CLI's folder (CSV, VTK, figures,
    ``summary.json``) is written there too. Without ``out`` the figures and their
    post-processing are skipped, so the summary has no ``omega_x_100_volume_m3``.
    """
    if case is None:
        src, kind = default_case(), "text"
    else:
        src, kind = _source(case)
    return _native.run(src, kind, None if out is None else os.fspath(out), progress)


def design_cost(
    case: Case,
    target: Union[None, str, Mapping[str, Any]] = None,
    variables: Optional[Mapping[str, float]] = None,
) -> float:
    """RMS distance [m] between the wake of one design and the target wake, √J.

    ``J`` is the cost of ``wakegait design`` (mean over the wake points of |W − W_d|², m²),
    computed by the same function, so ``design_cost(...) ** 2`` equals the ``cost_m2`` the
    CLI logs for that design. ``target`` takes the forms of ``design.target``: a
    ``wake_points.csv`` path, ``{"case": "file.toml"}`` or ``"bat-reference"`` (``None``: the
    case's own ``design.target``). ``variables`` maps ``[design.variables]`` names to values in
    interface units, e.g. ``{"proximal_chord": 0.17, "distal_sweep_deg": 9.0}``. Returns
    ``inf`` for an infeasible design (see :func:`evaluate_design` for the reason).

    The target wake is built on the first call and reused while the case's settings and the
    target (and a target file's size and modification time) stay the same, so an optimizer's
    calls cost one simulation each.
    """
    return evaluate_design(case, target, variables)["rms_m"]


def evaluate_design(
    case: Case,
    target: Union[None, str, Mapping[str, Any]] = None,
    variables: Optional[Mapping[str, float]] = None,
) -> Dict[str, Any]:
    """Like :func:`design_cost`, with the details: ``x`` (values in canonical order),
    ``cost_m2``, ``rms_m``, ``status`` (``ok`` | ``infeasible`` | ``failed``), ``reason``."""
    src, kind = _source(case)
    return _native.design_evaluation(
        src,
        kind,
        json.dumps(dict(variables or {})),
        None if target is None else json.dumps(target),
    )


def _sweep_task(state: Dict[str, Any], x: Sequence[float]) -> Dict[str, Any]:
    """One design of a sweep (module level, so process pools and Ray can pickle it)."""
    started = time.perf_counter()
    try:
        r = _native.sweep_evaluate(
            state["source"],
            state["kind"],
            state["design"],
            state["target_points"],
            state["target_gamma"],
            list(x),
        )
    except Exception as e:  # reported with the design, never lost
        r = {
            "x": list(x),
            "cost_m2": float("inf"),
            "rms_m": float("inf"),
            "status": "failed",
            "reason": f"{type(e).__name__}: {e}",
        }
    r["wall_time_s"] = time.perf_counter() - started
    return r


def _ray_task():
    import ray

    return ray.remote(num_cpus=1)(_sweep_task)


def sweep(
    case: Case,
    variables: Mapping[str, Sequence[float]],
    grid: Union[int, Mapping[str, int]],
    target: Union[None, str, Mapping[str, Any]] = None,
    backend: str = "process",
    workers: Optional[int] = None,
) -> Dict[str, Any]:
    """Evaluate a full design grid, as ``wakegait design`` with ``method = "grid"``.

    ``variables`` maps names to ``[lower, upper]`` bounds (interface units), ``grid`` is the
    points per variable (an int or ``{name: count}``, both bounds included), ``target`` as in
    :func:`design_cost` (``None``: the case's ``design.target``). The target wake is built once
    and sent to every task.

    ``backend``:

    - ``"serial"``: in this process;
    - ``"process"``: a local process pool (``concurrent.futures`` with the ``forkserver``
      start method, ``workers`` processes, default ``os.cpu_count()``);
    - ``"ray"``: one Ray task per design on the cluster ``ray.init()`` connected to (call
      ``ray.init(address=...)`` first for a cluster, or ``ray.init(num_cpus=2)`` for a local
      one; if Ray is not initialised, ``ray.init()`` starts a local cluster).

    Returns ``{"names", "points", "evaluations", "best", "wall_time_s"}``: ``evaluations`` in
    grid order (the CLI's ``evaluations.csv`` order), each ``{"index", "x", "cost_m2",
    "rms_m", "status", "reason", "wall_time_s"}``; a failed or infeasible design keeps its
    row with its reason. ``best`` is the lowest-cost evaluation (first on ties), or ``None``.
    """
    started = time.perf_counter()
    src, kind = _source(case)
    design: Dict[str, Any] = {
        "method": "grid",
        "variables": {k: [float(v[0]), float(v[1])] for k, v in variables.items()},
        "grid_points": grid if isinstance(grid, int) else dict(grid),
    }
    counts = (
        [grid] * len(variables) if isinstance(grid, int) else [int(n) for n in grid.values()]
    )
    total = 1
    for n in counts:
        total *= int(n)
    design["max_evaluations"] = max(1, total)
    if target is not None:
        design["target"] = target
    design_json = json.dumps(design)
    plan = _native.sweep_plan(src, kind, design_json)
    state = {
        "source": src,
        "kind": kind,
        "design": design_json,
        "target_points": plan["target_points"].tolist(),
        "target_gamma": plan["target_gamma"].tolist(),
    }
    points = plan["points"]
    if backend == "serial":
        results = [_sweep_task(state, x) for x in points]
    elif backend == "process":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # Not "fork": a forked child inherits Rayon's thread pool without its threads.
        ctx = multiprocessing.get_context("forkserver")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            results = list(pool.map(_sweep_task, [state] * len(points), points))
    elif backend == "ray":
        import ray

        if not ray.is_initialized():
            ray.init()
        task = _ray_task()
        ref = ray.put(state)
        futures = [task.remote(ref, x) for x in points]
        results = []
        for x, f in zip(points, futures):
            try:
                results.append(ray.get(f))
            except Exception as e:  # a lost worker: report, keep the row
                results.append(
                    {
                        "x": list(x),
                        "cost_m2": float("inf"),
                        "rms_m": float("inf"),
                        "status": "failed",
                        "reason": f"{type(e).__name__}: {e}",
                        "wall_time_s": float("nan"),
                    }
                )
    else:
        raise CaseError(
            f'backend = "{backend}": allowed "serial", "process" or "ray"'
        )
    for i, r in enumerate(results):
        r["index"] = i
    finite = [r for r in results if r["cost_m2"] != float("inf")]
    best = min(finite, key=lambda r: (r["cost_m2"], r["index"])) if finite else None
    return {
        "names": plan["names"],
        "points": points,
        "evaluations": results,
        "best": best,
        "wall_time_s": time.perf_counter() - started,
    }
