"""`design_cost` and `sweep` against `wakegait design` (method = "grid")."""

import csv
import math

import pytest
import wakegait

from conftest import DESIGN_CASE, run_cli


@pytest.fixture(scope="module")
def cli_grid(tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("design")
    case = d / "design.toml"
    case.write_text(DESIGN_CASE)
    r = run_cli(cli, "design", case, "--out", d / "out")
    assert r.returncode == 0, r.stderr
    with open(d / "out" / "evaluations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    rows.sort(key=lambda r: int(r["index"]))
    return case, rows


def cost(text):
    """evaluations.csv leaves cost_m2 empty for infeasible designs (cost +inf)."""
    return float(text) if text else math.inf


VARIABLES = {"proximal_chord": [0.10, 0.30], "distal_sweep_deg": [0.0, 30.0]}
GRID = {"proximal_chord": 3, "distal_sweep_deg": 3}


def test_design_cost_equals_the_logged_cost(cli_grid):
    case, rows = cli_grid
    for row in rows:
        values = {"proximal_chord": float(row["proximal_chord"]),
                  "distal_sweep_deg": float(row["distal_sweep_deg"])}
        e = wakegait.evaluate_design(case, "bat-reference", values)
        assert e["status"] == row["status"]
        # evaluations.csv holds the shortest round-trip form: bit-identical.
        assert e["cost_m2"] == cost(row["cost_m2"]), row
        rms = wakegait.design_cost(case, "bat-reference", values)
        assert rms == math.sqrt(cost(row["cost_m2"]))
        if row["status"] != "ok":
            assert e["reason"] and e["reason"] == row["reason"]


def test_design_cost_uses_the_case_target_by_default(cli_grid):
    case, rows = cli_grid
    row = next(r for r in rows if r["status"] == "ok")
    values = {"proximal_chord": float(row["proximal_chord"]),
              "distal_sweep_deg": float(row["distal_sweep_deg"])}
    assert wakegait.design_cost(case, None, values) ** 2 == pytest.approx(cost(row["cost_m2"]), rel=1e-15)


def test_design_cost_rejects_bad_variables(cli_grid):
    case, _ = cli_grid
    with pytest.raises(wakegait.CaseError, match=r"design\.variables\.proximal_chord = 0\.5: allowed"):
        wakegait.design_cost(case, "bat-reference", {"proximal_chord": 0.5})
    with pytest.raises(wakegait.CaseError, match=r"design\.variables\.wingspan"):
        wakegait.design_cost(case, "bat-reference", {"wingspan": 0.5})
    with pytest.raises(wakegait.CaseError, match=r"design\.target"):
        wakegait.design_cost(case, 42, {"proximal_chord": 0.15})


def _check_against_cli(result, rows):
    assert result["names"] == ["proximal_chord", "distal_sweep_deg"]
    ev = result["evaluations"]
    assert len(ev) == len(rows)
    for e, row in zip(ev, rows):
        assert e["index"] == int(row["index"])
        assert e["x"] == [float(row["proximal_chord"]), float(row["distal_sweep_deg"])]
        assert e["status"] == row["status"]
        assert e["cost_m2"] == cost(row["cost_m2"])
        if row["status"] != "ok":
            assert e["reason"] == row["reason"]


def test_local_sweep_equals_cli_grid(cli_grid):
    case, rows = cli_grid
    assert any(r["status"] == "infeasible" for r in rows)  # a failed design keeps its row
    for backend in ("serial", "process"):
        res = wakegait.sweep(case, VARIABLES, GRID, target="bat-reference", backend=backend, workers=2)
        _check_against_cli(res, rows)
        best = min((r for r in rows if r["status"] == "ok"), key=lambda r: float(r["cost_m2"]))
        assert res["best"]["index"] == int(best["index"])


def test_ray_local_sweep_equals_local_backend(cli_grid):
    import ray  # a test dependency (.ci/run installs it): missing is a failure, not a skip
    case, rows = cli_grid
    local = wakegait.sweep(case, VARIABLES, GRID, backend="serial")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = wakegait.sweep(case, VARIABLES, GRID, backend="ray")
    finally:
        ray.shutdown()
    strip = lambda res: [{k: v for k, v in e.items() if k != "wall_time_s"} for e in res["evaluations"]]
    assert strip(remote) == strip(local)
    _check_against_cli(remote, rows)


def test_sweep_rejects_bad_grid(cli_grid):
    case, _ = cli_grid
    with pytest.raises(wakegait.CaseError, match="grid_points"):
        wakegait.sweep(case, VARIABLES, {"proximal_chord": 1, "distal_sweep_deg": 3}, backend="serial")


def test_design_cost_builds_the_target_once(cli_grid, capfd):
    case, _ = cli_grid
    values = {"proximal_chord": 0.12, "distal_sweep_deg": 5.0}
    text = case.read_text().replace("frequency = 2.0", "frequency = 2.1")  # a new key
    capfd.readouterr()
    a = wakegait.design_cost(text, "bat-reference", values)
    first = capfd.readouterr().err
    b = wakegait.design_cost(text, "bat-reference", values)
    second = capfd.readouterr().err
    assert a == b
    assert "simulating the bat reference" in first and "simulating" not in second
