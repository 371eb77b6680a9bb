"""What importing warp-sph does to the program that imports it: nothing to Warp's global settings (each kernel module
sets its own options instead), and no optional package (pxr, matplotlib, mpi4py) is needed to import the core.

The imports run in fresh interpreters, so that nothing a test imported before counts."""
import json
import os
import subprocess
import sys

import warp as wp

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# every module of the installed packages, imported by walking them (warp_sph's own folder holds io, parallel, post;
# kernels, scenes and render are packages of their own folders, see pyproject.toml's package-dir)
_IMPORT_ALL = """
import importlib, pkgutil
def import_all(skip=()):
    for pkg in ("warp_sph", "warp_sph.kernels", "warp_sph.scenes", "warp_sph.render"):
        p = importlib.import_module(pkg)
        for m in pkgutil.walk_packages(p.__path__, pkg + "."):
            if m.name not in skip:
                importlib.import_module(m.name)
"""

_CONFIG_CHECK = _IMPORT_ALL + """
import json, types
import warp as wp
def public_config():
    return {k: repr(v) for k, v in vars(wp.config).items()
            if not k.startswith("_") and not callable(v) and not isinstance(v, types.ModuleType)}
before = public_config()
import warp_sph
import_all()
after = public_config()
print(json.dumps({k: [before.get(k), after.get(k)] for k in sorted(set(before) | set(after))
                  if before.get(k) != after.get(k)}))
"""

# the optional packages: the USD writer (warp_sph.render.usd) is the one module that needs pxr to import; the CLI and
# render.post_run import it where --usd asks for it
OPTIONAL = ("pxr", "matplotlib", "mpi4py")
NEEDS_PXR = ("warp_sph.render.usd",)

_OPTIONAL_CHECK = _IMPORT_ALL + f"""
import sys
for name in {OPTIONAL!r}:
    sys.modules[name] = None  # `import name` raises ImportError
import warp_sph
import warp_sph.cli
import_all(skip={NEEDS_PXR!r})
print("imported")
"""


def _python(code):
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-4000:]
    return p.stdout.strip().splitlines()[-1]


def test_import_leaves_warp_config_as_it_found_it():
    changed = json.loads(_python(_CONFIG_CHECK))
    assert changed == {}, f"importing warp_sph changed wp.config: {changed}"


def test_core_imports_without_the_optional_packages():
    assert _python(_OPTIONAL_CHECK) == "imported"


def test_kernels_of_the_package_are_forward_only():
    """The kernels a run builds (the package's modules and the per-configuration ones of module="unique") carry
    enable_backward=False as their module's option, as the global setting gave them before."""
    from warp._src.context import user_modules

    import warp_sph as ws
    from warp_sph import scenes

    sim = ws.Simulation(scenes.load("dam_break_2d", resolution=6), device="cpu")
    sim.advance(1)
    ours = []
    for module in list(user_modules.values()):
        for kernel in list(module.kernels.values()):
            if getattr(kernel.func, "__module__", "").startswith("warp_sph"):
                ours.append((module.name, kernel.key, (module.options | kernel.options)["enable_backward"]))
    assert len({m for m, _, _ in ours}) >= 5, ours
    assert [k for k in ours if k[2] is not False] == []
    assert wp.config.enable_backward is True  # Warp's default, untouched
