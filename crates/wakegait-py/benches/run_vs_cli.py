"""Python `wakegait.run` against the CLI on the same cases (docs/performance.md, "Python against the CLI").

    python crates/wakegait-py/benches/run_vs_cli.py target/release/wakegait [repeats]

The built-in paper case (three wings, free wake) with figures and VTK off, so both do exactly
the same work: CLI = the sum of summary.json's `wall_time_s` (per case: simulation and the
summary metrics, which include the half-stroke ω_x volumes) and, for reference, of
`simulation_time_s` (the simulation alone) and the command's wall time; Python = the wall time
of `wakegait.run(case)` around the whole call (parsing, simulation, metrics, array conversion).
Runs alternate; the minimum of each is reported (the machine is shared).
"""

import json
import pathlib
import subprocess
import sys
import tempfile
import time

import wakegait

cli = sys.argv[1]
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
text = wakegait.default_case().replace("figures = true", "figures = false").replace(
    "vtk = true", "vtk = false"
)
py, cl, sim, cmd = [], [], [], []
with tempfile.TemporaryDirectory() as d:
    case = pathlib.Path(d) / "case.toml"
    case.write_text(text)
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([cli, "run", str(case), "--out", f"{d}/out"], check=True,
                       stdin=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cmd.append(time.perf_counter() - t)
        s = json.loads(pathlib.Path(f"{d}/out/summary.json").read_text())
        cl.append(sum(c["wall_time_s"] for c in s["cases"]))
        sim.append(sum(c["simulation_time_s"] for c in s["cases"]))
        t = time.perf_counter()
        wakegait.run(text)
        py.append(time.perf_counter() - t)
print("CLI command wall [s]:  ", " ".join(f"{x:.3f}" for x in cmd))
print("CLI wall_time_s:       ", " ".join(f"{x:.3f}" for x in cl))
print("CLI simulation_time_s: ", " ".join(f"{x:.3f}" for x in sim))
print("Python run wall [s]:   ", " ".join(f"{x:.3f}" for x in py))
print(f"min: CLI wall_time_s {min(cl):.3f} s (simulation {min(sim):.3f} s, command "
      f"{min(cmd):.3f} s), Python {min(py):.3f} s, ratio Python / CLI {min(py) / min(cl):.3f}")
