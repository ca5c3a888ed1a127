"""`wakegait.run`, `check`, `default_case` against the CLI's files and messages."""

import csv
import json

import numpy as np
import pytest
import wakegait

from conftest import SMALL_CASE, run_cli

# Rust's {:.9e} and {:.6} (the CSV formats) and Python's %.9e / %.6f both round the exact
# binary value correctly, so equal printed numbers parse to the same double: comparing
# float(csv text) with float(format(value)) checks "to the last digit written".


def printed(v, like):
    """`v` printed the way the CSV cell `like` is (mantissa digits or decimals), parsed back."""
    if "e" in like or "E" in like:
        digits = len(like.lower().split("e")[0].split(".")[1]) if "." in like else 0
        return float(f"{v:.{digits}e}")
    digits = len(like.split(".")[1]) if "." in like else 0
    return float(f"{v:.{digits}f}")


def e9(v):
    return float(f"{v:.9e}")


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


# Every comparison runs under both aerodynamic models (issue 19 item 2: every consumer works
# with either); the UVLM case keeps the small case's morphing gait, so its wake has the wrist
# columns that `wake_points` takes on the element layout.
MODELS = {"ullt": "", "uvlm": '[aero]\nmodel = "uvlm"\nchordwise_panels = 2\n'}


@pytest.fixture(scope="module", params=sorted(MODELS))
def both(request, tmp_path_factory, cli):
    d = tmp_path_factory.mktemp("run-" + request.param)
    case = d / "small.toml"
    case.write_text(SMALL_CASE + MODELS[request.param])
    r = run_cli(cli, "run", case, "--out", d / "cli")
    assert r.returncode == 0, r.stderr
    (res,) = wakegait.run(case)
    return res, d / "cli" / "small", d / "cli" / "summary.json"


def test_forces_equal_forces_csv(both):
    res, folder, _ = both
    header, rows = read_csv(folder / "forces.csv")
    assert res["forces_columns"] == header
    assert header[:9] == ["t", "fx", "fy", "fz", "mx", "my", "mz", "lift", "thrust"]
    f = res["forces"]
    assert f.shape == (len(rows), len(header)) == (res["summary"]["steps"] + 1, len(header))
    for i, row in enumerate(rows):
        assert [float(x) for x in row] == [printed(v, x) for v, x in zip(f[i], row)], i
    assert np.array_equal(res["time"], f[:, 0])


def test_circulation_and_stations_equal_circulation_csv(both):
    res, folder, _ = both
    _, rows = read_csv(folder / "circulation.csv")
    g, cl, s = res["circulation"], res["lift_coefficient"], res["s"]
    n = s.shape[0]
    assert g.shape == cl.shape == (len(rows) // n, n)
    for k, row in enumerate(rows):
        step, i = divmod(k, n)
        assert int(row[1]) == i
        assert float(row[0]) == e9(res["time"][step])
        assert float(row[2]) == e9(s[i])
        assert float(row[3]) == e9(g[step, i])
        assert float(row[4]) == e9(cl[step, i])


def test_kinematics_equal_kinematics_csv(both):
    res, folder, _ = both
    header, rows = read_csv(folder / "kinematics.csv")
    assert res["kinematics_columns"] == header
    assert header[:2] == ["t", "phase_deg"] and "right_pitch_deg" in header
    k = res["kinematics"]
    assert k.shape == (len(rows), len(header))
    for i, row in enumerate(rows):
        assert [float(x) for x in row] == [printed(v, x) for v, x in zip(k[i], row)], i


def test_wake_structure_equals_wake_points_csv(both):
    res, folder, _ = both
    _, rows = read_csv(folder / "wake_points.csv")
    w, g = res["wake_points"], res["wake_gamma"]
    assert w.shape[2] == 3 and w.shape[:2] == g.shape
    assert w.shape[0] * w.shape[1] == len(rows)
    for row in rows:
        r, c = int(row[0]), int(row[1])
        assert [float(x) for x in row[2:5]] == [e9(v) for v in w[r, c]]
        if row[5] == "":
            assert np.isnan(g[r, c])
        else:
            assert float(row[5]) == e9(g[r, c])
    assert np.isnan(g[:, -1]).all()


def test_summary_equals_summary_json_except_timings(both):
    res, _, summary = both
    cli = json.loads(summary.read_text())["cases"][0]
    timing = {"wall_time_s", "simulation_time_s", "postprocessing_time_s"}
    assert set(cli) == set(res["summary"])
    for key in set(cli) - timing:
        assert res["summary"][key] == cli[key], key


def test_dict_text_and_path_give_the_same_run(tmp_path):
    case = {
        "name": "d",
        "solver": {"elements": 8, "steps_per_cycle": 20, "cycles": 1},
        "wake": {"mode": "off"},
    }
    text = 'name = "d"\n[solver]\nelements = 8\nsteps_per_cycle = 20\ncycles = 1\n[wake]\nmode = "off"\n'
    p = tmp_path / "d.toml"
    p.write_text(text)
    a, b, c = (wakegait.run(x)[0] for x in (case, text, p))
    assert np.array_equal(a["forces"], b["forces"]) and np.array_equal(b["forces"], c["forces"])
    assert a["wake_points"] is None


def test_out_writes_the_cli_folder(tmp_path):
    (res,) = wakegait.run(SMALL_CASE, out=tmp_path)
    assert (tmp_path / "summary.json").is_file()
    assert (tmp_path / "small" / "forces.csv").is_file()
    assert res["name"] == "small"


def test_nothing_is_written_without_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    wakegait.run(SMALL_CASE)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "patch, field",
    [
        ('[solver]\nelements = 3', "solver.elements"),
        ("[flight]\nspeed = -1.0", "flight.speed"),
        ('[wake]\nmode = "sideways"', "mode"),
        ("[wing]\nspan = 0.3\nbogus = 1", "bogus"),
    ],
)
def test_bad_input_raises_value_error_with_the_cli_message(tmp_path, cli, patch, field):
    text = 'name = "bad"\n' + patch + "\n"
    with pytest.raises(ValueError) as err:
        wakegait.check(text)
    assert isinstance(err.value, wakegait.CaseError)
    msg = str(err.value)
    assert field in msg
    p = tmp_path / "bad.toml"
    p.write_text(text)
    r = run_cli(cli, "check", p)
    assert r.returncode == 2
    assert r.stderr.strip() == "error: " + msg.strip()
    with pytest.raises(wakegait.CaseError):
        wakegait.run(text)


def test_out_of_range_message_names_field_value_and_range():
    with pytest.raises(wakegait.CaseError, match=r"solver\.elements = 3: allowed .*4 <= elements <= 400"):
        wakegait.run({"solver": {"elements": 3}})


def test_default_case_is_the_cli_default(cli):
    r = run_cli(cli, "config", "--print-default")
    assert r.stdout == wakegait.default_case()
    assert len(wakegait.check(wakegait.default_case())) == 3


def test_runs_in_threads_equal_sequential_runs():
    """`run` releases the GIL (Python::detach): concurrent runs from threads are independent."""
    from concurrent.futures import ThreadPoolExecutor

    cases = [SMALL_CASE.replace("elements = 8", f"elements = {n}") for n in (6, 8, 10, 12)]
    sequential = [wakegait.run(c)[0]["forces"] for c in cases]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = [r[0]["forces"] for r in pool.map(wakegait.run, cases)]
    for a, b in zip(sequential, threaded):
        assert np.array_equal(a, b)
