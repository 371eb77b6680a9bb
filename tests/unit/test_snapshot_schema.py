"""The snapshot's one field table (warp_sph/snapshot.py) and the kind enums (kernels/enums.py):
the HDF5 files hold exactly the table's datasets with its dtypes and shapes, and neither the field list nor a kind
number is written out again elsewhere in the package."""
import ast
import os

import h5py
import numpy as np

import warp_sph as ws
from warp_sph import scenes
from warp_sph.io import hdf5
from warp_sph.kernels import open_boundary as obk
from warp_sph.kernels import params, shifting
from warp_sph.kernels.enums import BoundaryKind, Kind, SurfaceClass
from warp_sph.snapshot import ATTR_NAMES, FIELD, FIELDS, schema_text

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SOURCES = ("warp_sph", "kernels", "scenes", "render")


def _py_files():
    for folder in SOURCES:
        for dirpath, dirnames, filenames in os.walk(os.path.join(ROOT, folder)):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            for f in filenames:
                if f.endswith(".py"):
                    yield os.path.join(dirpath, f)


def test_the_hdf5_layout_is_the_table(tmp_path):
    sim = ws.Simulation(scenes.load("dam_break_2d", resolution=8), device="cpu", out_dir=str(tmp_path),
                        quiet=True)
    sim.run(t_end=1e-4, output_every=1e-4)
    sim.close()
    n, dim = sim.solver.n, sim.pset.dim
    for path in sim.snapshot_files:
        with h5py.File(path, "r") as f:
            run_fields = {s.name for s in FIELDS if s.written_by == "run"}
            assert set(f.keys()) == run_fields, path
            for name in f.keys():
                spec = FIELD[name]
                assert f[name].dtype == np.dtype(spec.dtype), name
                assert f[name].shape == spec.dims(n, dim), name
            assert set(f.attrs) <= set(ATTR_NAMES) | {"format_version", "model"}


def test_the_hdf5_docstring_is_generated_from_the_table():
    assert schema_text() in hdf5.__doc__


def test_the_field_list_appears_once():
    """No literal tuple/list/set outside snapshot.py names six or more snapshot fields (a copy of the table; a
    module naming the few fields it reads, e.g. post/flow_map.py, is not one)."""
    names = set(FIELD)
    copies = []
    for path in _py_files():
        if path.endswith(os.path.join("warp_sph", "snapshot.py")):
            continue
        for node in ast.walk(ast.parse(open(path, encoding="utf-8").read(), path)):
            if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
                found = {e.value for e in node.elts if isinstance(e, ast.Constant) and e.value in names}
                if len(found) >= 6:
                    copies.append(f"{os.path.relpath(path, ROOT)}:{node.lineno} {sorted(found)}")
    assert not copies, "copies of the snapshot field list:\n" + "\n".join(copies)


KIND_CONSTANT_NAMES = {"FLUID", "WALL_FREE_SLIP", "WALL_NO_SLIP", "INLET", "OUTLET", "DEAD", "OB_INLET", "OB_OUTLET",
                       "FS_INTERIOR", "FS_VICINITY", "FS_SURFACE", "FS_SPLASH", "KIND_FLUID", "KIND_WALL_FREE",
                       "KIND_WALL_NOSLIP", "KIND_INLET", "KIND_OUTLET"}


def _int_literal(node):
    if isinstance(node, ast.Constant) and isinstance(node.value, int):
        return True
    return (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, int))  # wp.constant(0)


def test_kind_numbers_are_defined_once():
    """Only kernels/enums.py gives a kind or class a number; elsewhere the names are built from the enums."""
    bad = []
    for path in _py_files():
        if path.endswith(os.path.join("kernels", "enums.py")):
            continue
        for node in ast.walk(ast.parse(open(path, encoding="utf-8").read(), path)):
            if isinstance(node, ast.Assign):
                for t in node.targets:
                    elts = t.elts if isinstance(t, ast.Tuple) else [t]
                    if any(isinstance(e, ast.Name) and e.id in KIND_CONSTANT_NAMES for e in elts) \
                            and (_int_literal(node.value) or isinstance(node.value, ast.Tuple)):
                        bad.append(f"{os.path.relpath(path, ROOT)}:{node.lineno}")
    assert not bad, bad


def test_the_kernel_constants_are_the_enum_numbers():
    assert [params.FLUID, params.WALL_FREE_SLIP, params.WALL_NO_SLIP, params.INLET, params.OUTLET, obk.DEAD] == \
        [Kind.FLUID, Kind.WALL_FREE_SLIP, Kind.WALL_NO_SLIP, Kind.INLET, Kind.OUTLET, Kind.DEAD]
    assert [shifting.FS_INTERIOR, shifting.FS_VICINITY, shifting.FS_SURFACE, shifting.FS_SPLASH] == list(SurfaceClass)
    assert [obk.OB_INLET, obk.OB_OUTLET] == list(BoundaryKind)
    assert ws.Kind is Kind and ws.SurfaceClass is SurfaceClass
