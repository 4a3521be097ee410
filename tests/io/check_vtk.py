#!/usr/bin/env python3
"""Reads a ParaView series written by sinew (io/vtk.hpp) back with an independent reader,
Debian's python3-meshio, and checks it: the .pvd lists every mesh at every time, each .vtu
loads, has the points and cells its header states, one cell type (triangles or hexahedra),
and the fields velocity (3 components), volume_ratio, strain and activation on points and on
cells, all finite. Exits 77 (ctest's skip code) where meshio is missing.

    /usr/bin/python3 tests/io/check_vtk.py out/knee/knee_flexion.pvd [expected meshes]
"""
import math
import os
import sys
import xml.etree.ElementTree as ET

try:
    import meshio
    import numpy as np
except ImportError as e:
    print(f"SKIP: {e}; scripts/setup.sh --test installs Debian's python3-meshio")
    sys.exit(77)

pvd = sys.argv[1]
expected_meshes = int(sys.argv[2]) if len(sys.argv) > 2 else None
root = ET.parse(pvd).getroot()
assert root.get("type") == "Collection", f"{pvd}: not a VTK collection"
datasets = root.find("Collection").findall("DataSet")
times = sorted({float(d.get("timestep")) for d in datasets})
parts = sorted({int(d.get("part")) for d in datasets})
assert datasets, f"{pvd}: lists no data set"
assert len(datasets) == len(times) * len(parts), f"{pvd}: {len(datasets)} data sets, not {len(times)} x {len(parts)}"
if expected_meshes is not None:
    assert len(parts) == expected_meshes, f"{pvd}: {len(parts)} meshes, expected {expected_meshes}"
fields = {"velocity": 3, "volume_ratio": 1, "strain": 1, "activation": 1}
folder = os.path.dirname(pvd)
points_of = {}
for d in datasets:
    path = os.path.join(folder, d.get("file"))
    mesh = meshio.read(path, file_format="vtu")
    head = ET.parse(path).getroot().find("UnstructuredGrid").find("Piece")
    n, c = int(head.get("NumberOfPoints")), int(head.get("NumberOfCells"))
    assert mesh.points.shape == (n, 3), f"{path}: points {mesh.points.shape}, header says {n}"
    assert len(mesh.cells) == 1 and mesh.cells[0].type in ("triangle", "hexahedron"), f"{path}: cells {mesh.cells}"
    assert len(mesh.cells[0].data) == c, f"{path}: {len(mesh.cells[0].data)} cells, header says {c}"
    assert mesh.cells[0].data.max() < n, f"{path}: a cell names a point past the last"
    for name, comps in fields.items():
        p = np.asarray(mesh.point_data[name]).reshape(n, -1)
        q = np.asarray(mesh.cell_data[name][0]).reshape(c, -1)
        assert p.shape[1] == comps, f"{path}: point field {name} has {p.shape[1]} components"
        assert np.isfinite(p).all() and np.isfinite(q).all(), f"{path}: {name} is not finite"
    assert np.isfinite(mesh.points).all(), f"{path}: points are not finite"
    name = d.get("name")
    assert points_of.setdefault(name, n) == n, f"{path}: {name} changed its point count"
print(f"{pvd}: {len(times)} frames of {len(parts)} meshes ({', '.join(sorted(points_of))}), "
      f"t = {times[0]:g} to {times[-1]:g} s; every file read back by meshio")
