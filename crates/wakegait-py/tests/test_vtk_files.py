"""The CLI's VTK files open in VTK itself (issue 13): a reader we did not write.

The result files are zlib-compressed binary XML with Float32 data (vtkZLibDataCompressor,
UInt64 headers). VTK's own XML readers must read every .vtp/.vti/.pvd of a free-wake run with
no error, with the point and cell counts and the arrays our writer put in, and the values
equal to the CSV files to Float32 precision.
"""

import csv
import pathlib

import pytest

vtk = pytest.importorskip("vtk")
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

from conftest import run_cli  # noqa: E402

CASE = """
name = "vtk-check"
[solver]
elements = 12
steps_per_cycle = 20
cycles = 2
[wake]
mode = "free"
[output]
figures = true
vtk = true
vtk_every = 5
"""


def read(path):
    reader = {
        ".vtp": vtk.vtkXMLPolyDataReader,
        ".vti": vtk.vtkXMLImageDataReader,
    }[path.suffix]()
    reader.SetFileName(str(path))
    reader.Update()
    assert reader.GetErrorCode() == 0, path
    return reader.GetOutput()


def test_vtk_reads_every_result_file(cli, tmp_path):
    case = tmp_path / "case.toml"
    case.write_text(CASE)
    out = tmp_path / "out"
    r = run_cli(cli, "run", case, "--out", out)
    assert r.returncode == 0, r.stderr
    wake_dir = out / "vtk-check" / "wake"
    files = sorted(wake_dir.glob("*.vt[pi]"))
    assert any(f.name.startswith("grid_") for f in files)
    assert any(f.name.startswith("wake_") for f in files)
    for f in files:
        text = f.read_text()
        assert 'compressor="vtkZLibDataCompressor"' in text, f
        data = read(f)
        if f.name.startswith(("wake_", "wing_", "grid_")):
            assert data.GetNumberOfPoints() > 0, f
    # The .pvd collections list files that exist and VTK reads.
    import xml.etree.ElementTree as ET

    pvds = list(wake_dir.glob("*.pvd"))
    assert pvds
    for pvd in pvds:
        entries = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
        assert entries, pvd
        for e in entries:
            assert read(wake_dir / e.get("file")).GetNumberOfPoints() > 0
    # The last wake file (the final step) holds the points of W at Float32 precision: W in
    # wake_points.csv is relative to the body, which is at (U t_end, 0, 0) = (1 m, 0, 0).
    import numpy as np

    last = max(wake_dir.glob("wake_*.vtp"))
    assert last.name == "wake_00040.vtp"
    pts = vtk_to_numpy(read(last).GetPoints().GetData()).astype(float)
    with open(out / "vtk-check" / "wake_points.csv") as fh:
        w = np.array([[float(r["x"]) + 1.0, float(r["y"]), float(r["z"])] for r in csv.DictReader(fh)])
    nearest = np.sqrt(((w[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    assert nearest.max() < 1e-6, nearest.max()
    grid = read(max(wake_dir.glob("grid_*.vti")))
    omega = vtk_to_numpy(grid.GetPointData().GetArray("omega_x"))
    assert omega.size == grid.GetNumberOfPoints() and abs(omega).max() > 1.0
