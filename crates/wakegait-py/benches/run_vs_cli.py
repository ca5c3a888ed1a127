"""Python `wakegait.run` against the CLI on the same cases (README, "Python").

    python crates/wakegait-py/benches/run_vs_cli.py target/release/wakegait [repeats]

The built-in paper case (three wings, free wake) with figures and VTK off, so both do exactly
the simulation: CLI = the sum of summary.json's `simulation_time_s`; Python = the wall time of
`wakegait.run(case)` around the whole call (parsing, simulation, array conversion). Runs
alternate; the minimum of each is reported (the machine is shared).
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
py, cl = [], []
with tempfile.TemporaryDirectory() as d:
    case = pathlib.Path(d) / "case.toml"
    case.write_text(text)
    for _ in range(repeats):
        subprocess.run([cli, "run", str(case), "--out", f"{d}/out"], check=True,
                       stdin=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        s = json.loads(pathlib.Path(f"{d}/out/summary.json").read_text())
        cl.append(sum(c["simulation_time_s"] for c in s["cases"]))
        t = time.perf_counter()
        wakegait.run(text)
        py.append(time.perf_counter() - t)
print("CLI simulation_time_s:", " ".join(f"{x:.3f}" for x in cl))
print("Python run wall [s]:  ", " ".join(f"{x:.3f}" for x in py))
print(f"min: CLI {min(cl):.3f} s, Python {min(py):.3f} s, ratio {min(py) / min(cl):.3f}")
