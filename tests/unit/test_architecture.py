"""The package's import graph: one-way dependencies, read from the source with ast (no import runs).

Layers, lowest first:
    warp_sph.kernels     the Warp kernels: import nothing of the package above them
    core                 warp_sph without the layers below: the facade, model, scene, solver, simulation, the run
                         rules, io, post, parallel; it imports no scene and no renderer
    warp_sph.render      output for people (USD, images), on the core
    warp_sph.scenes      the scene registry and the scenes: the public API only (the `warp_sph` facade and its
                         public modules), so the facade must not import them
    warp_sph.validation  validation cases, on the scenes
    warp_sph.cli         argument parsing over all of the above
A module depends on another however it reaches it: an import statement (also one inside a function; relative ones
resolved; `from a import b` counts a.b where b is a module, else a), importlib.import_module / __import__ of a constant name
(an f-string with a constant prefix reaches every module under that prefix), an attribute of an imported module that
is a module itself (`ws.solver` after `import warp_sph as ws`), and a scene loaded from the registry by its name
(`scenes.load("dam_break_2d")` reaches warp_sph.scenes.dam_break_2d).  Importing by folder name (`import kernels`,
`from scenes import ...`) works in a source checkout only and is refused everywhere."""
import ast
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# installed package name -> source folder (pyproject.toml's package-dir mapping)
PACKAGE_DIRS = {"warp_sph": "warp_sph", "warp_sph.kernels": "kernels", "warp_sph.scenes": "scenes",
                "warp_sph.render": "render"}
FOLDER_NAMES = {folder for pkg, folder in PACKAGE_DIRS.items() if pkg != folder}  # kernels, scenes, render
PUBLIC_FOR_SCENES = {"warp_sph", "warp_sph.analysis", "warp_sph.reference", "warp_sph.errors"}
SCENE_LOADERS = ("load", "module", "load_arguments")  # functions of the registry that take a scene's name
LAYERS = ("warp_sph.kernels", "warp_sph.render", "warp_sph.scenes", "warp_sph.validation", "warp_sph.cli")
# what each layer may depend on, beside itself
BELOW = {"warp_sph.kernels": set(), "core": {"warp_sph.kernels"},
         "warp_sph.render": {"warp_sph.kernels", "core"},
         "warp_sph.scenes": {"core"},
         "warp_sph.validation": {"core", "warp_sph.scenes"},
         "warp_sph.cli": {"warp_sph.kernels", "core", "warp_sph.render", "warp_sph.scenes", "warp_sph.validation"}}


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


def _dotted(node):
    """'a.b.c' for the expression a.b.c (names and attributes only), else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return ".".join([node.id] + parts[::-1])


def _from_module(node, here):
    """The absolute module of `from ... import` in package `here`."""
    if not node.level:
        return node.module or ""
    base = here.split(".")[: len(here.split(".")) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _bindings(tree, here, mods):
    """{local name: module} of the names the imports bind to modules of the package (`ws` -> warp_sph)."""
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    bound[a.asname] = a.name
                else:
                    bound[a.name.split(".")[0]] = a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            mod = _from_module(node, here)
            for a in node.names:
                if f"{mod}.{a.name}" in mods:
                    bound[a.asname or a.name] = f"{mod}.{a.name}"
                elif mod == "warp_sph.scenes" and a.name in SCENE_LOADERS:
                    bound[a.asname or a.name] = f"{mod}.{a.name}"  # a loader imported by name
    return bound


def _named_modules(call, mods):
    """The package modules a call reaches by a name it is given: importlib.import_module / __import__ of a constant
    (or of an f-string's constant prefix: every module under it)."""
    arg = call.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        return [arg.value]
    if isinstance(arg, ast.JoinedStr) and arg.values and isinstance(arg.values[0], ast.Constant):
        prefix = arg.values[0].value
        return [m for m in mods if m.startswith(prefix)]
    return []


def dependencies(name, source, mods):
    """The package modules that module `name` (of source text `source`) depends on, by every way listed above."""
    is_pkg = name in PACKAGE_DIRS or mods.get(name, "").endswith("__init__.py")
    here = name if is_pkg else name.rsplit(".", 1)[0]
    tree = ast.parse(source)
    bound = _bindings(tree, here, mods)
    targets = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):  # the modules named, and `mod` itself where a name is taken from it
            mod = _from_module(node, here)
            named = [f"{mod}.{a.name}" for a in node.names]
            targets += named + ([mod] if any(t not in mods for t in named) else [])
        elif isinstance(node, ast.Attribute):
            dotted = _dotted(node)
            root = dotted.split(".")[0] if dotted else None
            if root in bound:
                targets.append(bound[root] + dotted[len(root):])
        elif isinstance(node, ast.Call) and node.args:
            fn = _dotted(node.func) or ""
            if fn.split(".")[-1] in ("import_module", "__import__"):
                targets += _named_modules(node, mods)
            root = fn.split(".")[0]
            full = bound[root] + fn[len(root):] if root in bound else fn
            arg = node.args[0]
            if full in {f"warp_sph.scenes.{f}" for f in SCENE_LOADERS} and isinstance(arg, ast.Constant) \
                    and isinstance(arg.value, str):
                targets.append(f"warp_sph.scenes.{arg.value}")
    out = set()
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
    return mods, {m: dependencies(m, open(p, encoding="utf-8").read(), mods) for m, p in mods.items()}


def _under(m, pkg):
    return m == pkg or m.startswith(pkg + ".")


def _layer(m):
    return next((layer for layer in LAYERS if _under(m, layer)), "core")


# ---------------------------------------------------------------------------------------------- the rules
def import_cycles(g):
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
    return cycles


def upward_imports(g):
    """{module: the modules it depends on in a layer not below its own}."""
    bad = {m: sorted(t for t in ts if _layer(t) != _layer(m) and _layer(t) not in BELOW[_layer(m)])
           for m, ts in g.items()}
    return {m: t for m, t in bad.items() if t}


def scene_imports_outside_the_core(g):
    """{module outside the layers above the scenes: the scenes it depends on}."""
    bad = {m: sorted(t for t in ts if _under(t, "warp_sph.scenes")) for m, ts in g.items()
           if _layer(m) not in ("warp_sph.scenes", "warp_sph.validation", "warp_sph.cli")}
    return {m: t for m, t in bad.items() if t}


def private_imports_of_scenes(g):
    """{scene module (the registry included): the modules it uses beside the public API and the scenes}."""
    bad = {m: sorted(t for t in ts if t not in PUBLIC_FOR_SCENES and not _under(t, "warp_sph.scenes"))
           for m, ts in g.items() if _under(m, "warp_sph.scenes")}
    return {m: t for m, t in bad.items() if t}


def folder_name_imports(path, source):
    """The imports of a source file that name a package by its folder (kernels, scenes, render)."""
    bad = []
    for node in ast.walk(ast.parse(source, path)):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and not node.level:
            names = [node.module or ""]
        elif isinstance(node, ast.Call) and node.args and (_dotted(node.func) or "").split(".")[-1] in \
                ("import_module", "__import__"):
            arg = node.args[0]
            names = [arg.value] if isinstance(arg, ast.Constant) and isinstance(arg.value, str) else []
        bad += [f"{path}:{node.lineno} {n}" for n in names if n.split(".")[0] in FOLDER_NAMES]
    return bad


def _python_files():
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if not d.startswith(".") and d not in ("__pycache__", "build")]
        for f in filenames:
            if f.endswith(".py"):
                yield os.path.join(dirpath, f)


# ---------------------------------------------------------------------------------------------- the package
def test_no_import_cycle():
    _, g = _graph()
    cycles = import_cycles(g)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_each_layer_depends_only_on_the_layers_below_it():
    _, g = _graph()
    assert not upward_imports(g)


def test_kernels_import_nothing_above_them():
    _, g = _graph()
    bad = {m: sorted(t for t in ts if not _under(t, "warp_sph.kernels"))
           for m, ts in g.items() if _under(m, "warp_sph.kernels")}
    assert not {m: t for m, t in bad.items() if t}, bad


def test_core_never_imports_render():
    _, g = _graph()
    bad = {m: sorted(t for t in g[m] if _under(t, "warp_sph.render")) for m in g if _layer(m) == "core"}
    assert not {m: t for m, t in bad.items() if t}, bad


def test_core_imports_no_scene():
    """Not the facade (the scenes import it), not by a scene's name: the scenes are a layer above the core."""
    _, g = _graph()
    assert not scene_imports_outside_the_core(g)


def test_scenes_use_the_public_api_only():
    _, g = _graph()
    assert not private_imports_of_scenes(g)


def test_no_import_by_folder_name():
    bad = [b for p in _python_files() for b in folder_name_imports(os.path.relpath(p, ROOT),
                                                                    open(p, encoding="utf-8").read())]
    assert not bad, bad


@pytest.mark.parametrize("layer, least", [("warp_sph.kernels", 3), ("warp_sph.render", 3), ("warp_sph.scenes", 3),
                                          ("warp_sph.validation", 1), ("warp_sph.cli", 3), ("core", 10)])
def test_the_walk_sees_every_layer(layer, least):
    # the checks above pass vacuously if the walk finds no module of a layer (a moved folder, say)
    mods, _ = _graph()
    assert sum(_layer(m) == layer for m in mods) >= least


def test_the_walk_sees_scenes_loaded_by_name():
    _, g = _graph()
    assert "warp_sph.scenes.hydrostatic_2d" in g["warp_sph.validation"]


# ---------------------------------------------------------------------------------------------- the checks can fail
# each rule above, shown a module that breaks it: a rule that cannot fail guards nothing
def _one(name, source, mods):
    return {name: dependencies(name, source, mods)}


@pytest.mark.parametrize("name, source, reached", [
    ("warp_sph", "from . import scenes", "warp_sph.scenes"),
    ("warp_sph.solver", "import warp_sph.scenes.dam_break_2d", "warp_sph.scenes.dam_break_2d"),
    ("warp_sph.scenes.dam_break_2d", "import warp_sph as ws\nws.solver.Solver(None)", "warp_sph.solver"),
    ("warp_sph.scenes.dam_break_2d", "from warp_sph import io\nio.hdf5.read_snapshot('a')", "warp_sph.io.hdf5"),
    ("warp_sph.scenes", "from warp_sph.model import Model", "warp_sph.model"),
    ("warp_sph.simulation", "from warp_sph import scenes\nscenes.load('hydrostatic_2d')",
     "warp_sph.scenes.hydrostatic_2d"),
    ("warp_sph.simulation", "import warp_sph as ws\nws.scenes.module('channel_2d')", "warp_sph.scenes.channel_2d"),
    ("warp_sph.simulation", "from warp_sph.scenes import load as get\nget('couette_2d')", "warp_sph.scenes.couette_2d"),
    ("warp_sph.simulation", "import importlib\nimportlib.import_module('warp_sph.validation')", "warp_sph.validation"),
    ("warp_sph.simulation", "__import__('warp_sph.render.usd')", "warp_sph.render.usd"),
    ("warp_sph.scenes", "import importlib\ndef f(n):\n    return importlib.import_module(f'warp_sph.scenes.{n}')",
     "warp_sph.scenes.dam_break_3d"),
])
def test_the_graph_sees_every_way_of_reaching_a_module(name, source, reached):
    mods = _modules()
    assert reached in dependencies(name, source, mods)


def test_the_rules_flag_what_breaks_them():
    mods = _modules()
    facade = _one("warp_sph", "from . import scenes", mods)
    assert scene_imports_outside_the_core(facade) == {"warp_sph": ["warp_sph.scenes"]}
    by_name = _one("warp_sph.simulation", "from warp_sph import scenes\nscenes.load('dam_break_2d')", mods)
    assert scene_imports_outside_the_core(by_name) == {
        "warp_sph.simulation": ["warp_sph.scenes", "warp_sph.scenes.dam_break_2d"]}
    registry = _one("warp_sph.scenes", "from warp_sph.model import Model", mods)
    assert private_imports_of_scenes(registry) == {"warp_sph.scenes": ["warp_sph.model"]}
    attribute = _one("warp_sph.scenes.channel_2d", "import warp_sph as ws\nws.solver.Solver", mods)
    assert private_imports_of_scenes(attribute) == {"warp_sph.scenes.channel_2d": ["warp_sph.solver"]}
    upward = _one("warp_sph.simulation", "import importlib\nimportlib.import_module('warp_sph.cli')", mods)
    assert upward_imports(upward) == {"warp_sph.simulation": ["warp_sph.cli"]}
    cycle = {"warp_sph": {"warp_sph.scenes"}, "warp_sph.scenes": {"warp_sph"}}
    assert import_cycles(cycle) == ["warp_sph -> warp_sph.scenes -> warp_sph"]
    assert folder_name_imports("t.py", "import kernels.enums\nfrom scenes import dam_break_2d\n"
                                       "import importlib\nimportlib.import_module('render.usd')\n") == [
        "t.py:1 kernels.enums", "t.py:2 scenes", "t.py:4 render.usd"]
    assert folder_name_imports("t.py", "from warp_sph.kernels import enums\nfrom . import scenes\n") == []
