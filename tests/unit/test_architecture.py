"""The package's import graph: one-way dependencies, read from the source with ast (no import runs).

Layers, lowest first: warp_sph.kernels (Warp kernels: import nothing of the package above them) <- the core
(warp_sph: model, scene, solver, simulation, io, post, parallel) <- warp_sph.render (output for people: USD, images)
<- warp_sph.cli.  Scenes (warp_sph.scenes.*) use the public API only: the `warp_sph` facade and its public modules.
Every import counts, also one inside a function."""
import ast
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# installed package name -> source folder (pyproject.toml's package-dir mapping)
PACKAGE_DIRS = {"warp_sph": "warp_sph", "warp_sph.kernels": "kernels", "warp_sph.scenes": "scenes",
                "warp_sph.render": "render"}
PUBLIC_FOR_SCENES = {"warp_sph", "warp_sph.analysis", "warp_sph.reference", "warp_sph.errors", "warp_sph.scenes"}


def _modules():
    """{dotted module name: source path} for every module of the installed packages."""
    mods = {}
    for pkg, folder in PACKAGE_DIRS.items():
        base = os.path.join(ROOT, folder)
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            rel_dir = os.path.relpath(dirpath, base)
            parts = [] if rel_dir == "." else rel_dir.split(os.sep)
            if pkg == "warp_sph" and parts and "warp_sph." + parts[0] in PACKAGE_DIRS:
                continue
            for f in filenames:
                if f.endswith(".py"):
                    stem = f[:-3]
                    name = ".".join([pkg] + parts + ([] if stem == "__init__" else [stem]))
                    mods[name] = os.path.join(dirpath, f)
    return mods


def _imports(name, path, mods):
    """The package modules that module `name` imports (relative imports resolved; `from a import b` counts a.b
    where b is a module)."""
    is_pkg = path.endswith("__init__.py")
    here = name if is_pkg else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(open(path, encoding="utf-8").read(), path)):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: len(here.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            if not t.startswith("warp_sph"):
                continue
            while t not in mods and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in mods and t != name:
                out.add(t)
    return out


def _graph():
    mods = _modules()
    return mods, {m: _imports(m, p, mods) for m, p in mods.items()}


def _under(m, pkg):
    return m == pkg or m.startswith(pkg + ".")


def test_no_import_cycle():
    _, g = _graph()
    state, cycles = {}, []

    def visit(u, stack):
        state[u] = 1
        stack.append(u)
        for v in sorted(g[u]):
            if state.get(v) == 1:
                cycles.append(" -> ".join(stack[stack.index(v):] + [v]))
            elif v not in state:
                visit(v, stack)
        stack.pop()
        state[u] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_kernels_import_nothing_above_them():
    _, g = _graph()
    bad = {m: sorted(t for t in ts if not _under(t, "warp_sph.kernels"))
           for m, ts in g.items() if _under(m, "warp_sph.kernels")}
    assert not {m: t for m, t in bad.items() if t}, bad


def test_core_never_imports_render():
    _, g = _graph()
    core = [m for m in g if not (_under(m, "warp_sph.render") or _under(m, "warp_sph.cli")
                                 or _under(m, "warp_sph.scenes"))]
    bad = {m: sorted(t for t in g[m] if _under(t, "warp_sph.render")) for m in core}
    assert not {m: t for m, t in bad.items() if t}, bad


def test_scenes_use_the_public_api_only():
    _, g = _graph()
    bad = {}
    for m, ts in g.items():
        if _under(m, "warp_sph.scenes") and m != "warp_sph.scenes":
            wrong = sorted(t for t in ts if t not in PUBLIC_FOR_SCENES and not _under(t, "warp_sph.scenes"))
            if wrong:
                bad[m] = wrong
    assert not bad, bad


@pytest.mark.parametrize("layer", ["warp_sph.kernels", "warp_sph.render", "warp_sph.scenes"])
def test_the_walk_sees_every_layer(layer):
    # the checks above pass vacuously if the walk finds no module of a layer (a moved folder, say)
    mods, _ = _graph()
    assert sum(_under(m, layer) for m in mods) >= 3
