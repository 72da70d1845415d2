#!/usr/bin/env python3
"""Reads the files of tests/io/write_samples.cpp back with meshio and h5py (issue 12: the XDMF
that efg writes must open in the tools people use). Usage: meshio_round_trip.py DIR"""
import sys

import h5py
import meshio
import numpy as np


def check(condition, what):
    if not condition:
        sys.exit(f"meshio round trip: {what}")


def main():
    folder = sys.argv[1]
    n, m = 12, 5
    x = np.array([[0.5 * i, 1.0 - 0.25 * i] for i in range(n)])

    mesh = meshio.read(f"{folder}/nodes.xmf")
    check(np.array_equal(mesh.points, x), f"node positions {mesh.points[:2]} ...")
    check(len(mesh.cells) == 1 and mesh.cells[0].type == "vertex" and len(mesh.cells[0].data) == n,
          f"cells {mesh.cells}")
    check(np.array_equal(np.ravel(mesh.cells[0].data), np.arange(n)), "vertex connectivity")
    check(np.allclose(mesh.point_data["displacement"], 0.01 * x), "displacement")
    check(np.array_equal(np.ravel(mesh.point_data["sigma_yy"]), 2.0 * np.arange(n)), "sigma_yy by name")
    check(np.allclose(np.ravel(mesh.point_data["support"]), 1.5), "support radii")

    points = meshio.read(f"{folder}/nodes_points.xmf")
    check(np.allclose(points.points, x[:m] + 0.125), "sample points")
    check(np.allclose(np.ravel(points.point_data["von_mises"]), x[:m, 0] + 0.125), "point field")

    raster = meshio.read(f"{folder}/raster_points.xmf")
    check(len(raster.cells) == 1 and raster.cells[0].type == "quad" and len(raster.cells[0].data) == 6,
          f"raster cells {raster.cells}")
    check(np.array_equal(raster.cells[0].data[0], [0, 1, 5, 4]), f"first quad {raster.cells[0].data[0]}")
    columns, rows = raster.points[:, 0], -raster.points[:, 1]
    check(np.allclose(np.ravel(raster.point_data["f"]), columns + 10 * rows), "raster field")

    with h5py.File(f"{folder}/nodes.h5", "r") as f:
        def text(v):
            return v.decode() if isinstance(v, bytes) else str(v)
        check(text(f.attrs["efg_version"]).count(".") == 2, f"efg_version {f.attrs.get('efg_version')}")
        check(text(f.attrs["problem"]) == "round trip", "run attribute")
        check(text(f["/nodes"].attrs["units"]) == "mm", "units of /nodes")
        check(text(f["/fields/sigma_xx"].attrs["units"]) == "MPa", "units of sigma_xx")
        check(f["/topology/nodes"].dtype.kind == "i", "integer connectivity")

    with meshio.xdmf.TimeSeriesReader(f"{folder}/series.xmf") as reader:
        positions, cells = reader.read_points_cells()
        check(np.allclose(positions, x), "time series: points of frame 0")
        check(reader.num_steps == 4, f"time series: {reader.num_steps} steps")
        for k in range(reader.num_steps):
            t, data, _ = reader.read_data(k)
            check(t == float(k), f"time of step {k}: {t}")
            check(np.allclose(data["displacement"], 0.1 * k), f"displacement of step {k}")
            check(np.allclose(np.ravel(data["e_rr"]), 0.01 * k), f"e_rr of step {k}")
    with h5py.File(f"{folder}/series.h5", "r") as f:
        check(np.allclose(f["/steps/3/points"][()], x + 0.3), "moved points of frame 3")
    print(f"meshio {meshio.__version__}, h5py {h5py.__version__}: nodes, points, a raster and a 4-frame series read back")


if __name__ == "__main__":
    main()
