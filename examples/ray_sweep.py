"""A design grid on Ray: the robot design of README ("Robot design") as an 8 x 8 sweep of
(c_p, Λ_d) against the bat reference, one Ray task per design (prescribed wake, 40 elements,
100 steps per cycle, 3 cycles: about 0.1 s per design).

    pip install crates/wakegait-py ray
    python examples/ray_sweep.py                      # local Ray with 2 CPUs
    python examples/ray_sweep.py --cli target/release/wakegait   # also run `wakegait design`
                                                      # on the same grid and compare

On a cluster: start it (`ray start --head` on one machine, `ray start --address=HEAD:6379` on
the others, each with `pip install wakegait`), then run this script with
`--address auto` (or `--address ray://HEAD:10001` from outside). Every worker needs the
wakegait package; the case and the target wake travel with the tasks.
"""

import argparse
import csv
import json
import pathlib
import subprocess
import tempfile
import time

import ray
import wakegait

HERE = pathlib.Path(__file__).resolve().parent
CASE = HERE / "robot-design-grid.toml"
VARIABLES = {"proximal_chord": [0.05, 0.23], "distal_sweep_deg": [0.0, 45.0]}
GRID = {"proximal_chord": 8, "distal_sweep_deg": 8}


def cli_grid(cli):
    """The same grid with `wakegait design`: costs in order, the command's wall time, and its
    target + search time from design.json (without the figures and the best-wake rerun)."""
    text = CASE.read_text().replace(
        "grid_points = { proximal_chord = 19, distal_sweep_deg = 19 }",
        "grid_points = { proximal_chord = 8, distal_sweep_deg = 8 }",
    )
    with tempfile.TemporaryDirectory() as d:
        case = pathlib.Path(d) / "grid64.toml"
        case.write_text(text)
        t = time.perf_counter()
        # Exit code 1 = no feasible design: the log is still there.
        subprocess.run([cli, "design", str(case), "--out", str(pathlib.Path(d) / "out")],
                       check=False, stdin=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        with open(pathlib.Path(d) / "out" / "evaluations.csv", newline="") as f:
            rows = sorted(csv.DictReader(f), key=lambda r: int(r["index"]))
        info_path = pathlib.Path(d) / "out" / "design.json"
        info = json.loads(info_path.read_text()) if info_path.exists() else None
    costs = [float(r["cost_m2"]) if r["cost_m2"] else float("inf") for r in rows]
    search = info["target_time_s"] + info["search_time_s"] if info else float("nan")
    return costs, wall, search


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    ap.add_argument("--cli", default=None, help="wakegait binary to compare with")
    args = ap.parse_args()

    t = time.perf_counter()
    if args.address:
        ray.init(address=args.address)
    else:
        ray.init(num_cpus=2, include_dashboard=False)
    startup = time.perf_counter() - t

    res = wakegait.sweep(CASE, VARIABLES, GRID, backend="ray")
    ray.shutdown()
    best = res["best"]
    print(f"ray.init: {startup:.2f} s; sweep of {len(res['evaluations'])} designs: "
          f"{res['wall_time_s']:.2f} s (target wake included)")
    if best is None:
        print("no feasible design in the grid (reasons below)")
    else:
        print("best: " + ", ".join(f"{n} = {v:.4f}" for n, v in zip(res["names"], best["x"]))
              + f": RMS {best['rms_m'] * 1e3:.2f} mm")
    for e in res["evaluations"]:
        if e["status"] != "ok":
            print(f"design {e['index']} {e['x']}: {e['status']}: {e['reason']}")

    if args.cli:
        costs, wall, search = cli_grid(args.cli)
        same = costs == [e["cost_m2"] for e in res["evaluations"]]
        print(f"wakegait design (same grid): {wall:.2f} s in all, {search:.2f} s target + "
              f"search; costs identical: {same}")
        print(f"time ratio Ray sweep / CLI target + search: {res['wall_time_s'] / search:.2f} "
              f"(with ray.init: {(res['wall_time_s'] + startup) / search:.2f})")
        if not same:
            raise SystemExit("the Ray sweep differs from the CLI grid")


if __name__ == "__main__":
    main()
