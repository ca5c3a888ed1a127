"""Fixtures: the CLI binary (to compare against) and small cases."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]

SMALL_CASE = """
name = "small"
[solver]
elements = 8
steps_per_cycle = 20
cycles = 2
[wake]
mode = "prescribed"
[output]
figures = false
vtk = false
"""

# A grid design with one infeasible column (proximal_chord = 0.30 m: the tip chord is < 0).
DESIGN_CASE = """
name = "small-design"
[gait]
frequency = 2.0
morphing = "three-axes"
[wing]
planform = "armwing"
span = 0.34
mean_chord = 0.15
proximal_span = 0.05
[solver]
elements = 8
steps_per_cycle = 20
cycles = 2
[wake]
mode = "prescribed"
[design]
target = "bat-reference"
method = "grid"
max_evaluations = 9
grid_points = { proximal_chord = 3, distal_sweep_deg = 3 }
[design.variables]
proximal_chord = [0.10, 0.30]
distal_sweep_deg = [0.0, 30.0]
"""


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The `wakegait` binary: $WAKEGAIT_BIN, else target/{release,debug}, else built."""
    env = os.environ.get("WAKEGAIT_BIN")
    if env:
        p = pathlib.Path(env)
        assert p.is_file(), f"WAKEGAIT_BIN={env} does not exist"
        return p
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "wakegait"
        if p.is_file():
            return p
    subprocess.run(
        ["cargo", "build", "-p", "wakegait-cli", "--bin", "wakegait"], cwd=REPO, check=True
    )
    return REPO / "target" / "debug" / "wakegait"


def run_cli(cli, *args, cwd=None):
    return subprocess.run(
        [str(cli), *map(str, args)], cwd=cwd, capture_output=True, text=True, stdin=subprocess.DEVNULL
    )
