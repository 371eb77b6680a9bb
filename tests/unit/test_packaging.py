"""The wheel: `pip install .` (not editable) must give a package that imports and runs.  The package list in
pyproject.toml must name every package folder under its package-dir mapping (a folder left out is missing from the
wheel, and `import warp_sph` fails there while an editable install, which reads the source tree, works)."""
import os
import shutil
import socket
import subprocess
import sys

import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _setuptools_table():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]


def _package_folders(mapping):
    """{installed package name: folder} of every folder holding an __init__.py under the package-dir mapping."""
    found = {}
    for pkg, folder in mapping.items():
        base = os.path.join(ROOT, folder)
        for dirpath, dirnames, filenames in os.walk(base):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            if "__init__.py" not in filenames:
                continue
            rel = os.path.relpath(dirpath, base)
            name = pkg if rel == "." else pkg + "." + rel.replace(os.sep, ".")
            found.setdefault(name, os.path.relpath(dirpath, ROOT))
    # a folder mapped to a package of its own (kernels -> warp_sph.kernels) is not also a subpackage elsewhere
    return {name: folder for name, folder in found.items() if mapping.get(name, folder) == folder}


def test_package_list_names_every_package_folder():
    table = _setuptools_table()
    listed, mapping = set(table["packages"]), table["package-dir"]
    folders = _package_folders(mapping)
    assert "warp_sph.post" in folders  # the walk sees the subpackages
    assert sorted(set(folders) - listed) == [], "packages missing from pyproject.toml [tool.setuptools] packages"
    assert sorted(listed - set(folders)) == [], "packages listed in pyproject.toml without a folder"


def _pypi_reachable():
    try:
        socket.create_connection(("pypi.org", 443), timeout=3).close()
        return True
    except OSError:
        return False


def _source_copy(dst):
    """The files a wheel is built from, copied (the build writes build/ and *.egg-info beside them)."""
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(os.path.join(ROOT, f), dst)
    for folder in {f.split("/")[0] for f in _setuptools_table()["package-dir"].values()}:
        shutil.copytree(os.path.join(ROOT, folder), os.path.join(dst, folder),
                        ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def _see_system_packages(py):
    """Let the venv of `py` import the dependencies this interpreter has (warp-lang, numpy, h5py, usd-core: not
    downloaded again) by plain path entries to their folders.  Not --system-site-packages: that also runs the
    system's .pth files, among them the finder of an editable warp_sph install, which would supply every module the
    wheel lacks."""
    import importlib.util

    folders = []
    for mod in ("warp", "numpy", "h5py", "pxr"):
        spec = importlib.util.find_spec(mod)
        if spec is not None and spec.origin:
            folder = os.path.dirname(os.path.dirname(spec.origin))
            folders += [folder] if folder not in folders else []
    venv_site = subprocess.run([str(py), "-c", "import site; print(site.getsitepackages()[0])"], capture_output=True,
                               text=True, check=True).stdout.strip()
    with open(os.path.join(venv_site, "dependencies.pth"), "w") as f:
        f.write("\n".join(folders) + "\n")


def test_wheel_installs_non_editable_and_runs(tmp_path):
    """Build the wheel (pip's isolated build fetches setuptools from PyPI: skipped without network), install it into
    a fresh virtual environment and run a tiny dam break from another folder."""
    if not _pypi_reachable():
        pytest.skip("building the wheel needs PyPI (setuptools in pip's isolated build environment)")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_REQUIRE_VIRTUALENV")}
    src, wheels, venv, work = (tmp_path / d for d in ("src", "wheels", "venv", "work"))
    for d in (src, work):
        d.mkdir()
    _source_copy(src)

    def call(*cmd, cwd=tmp_path):
        p = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, f"{' '.join(map(str, cmd))}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
        return p.stdout

    call(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, src)
    (wheel,) = wheels.glob("warp_sph-*.whl")
    call(sys.executable, "-m", "venv", venv)
    py = venv / "bin" / "python"
    _see_system_packages(py)
    call(py, "-m", "pip", "install", "--no-deps", "--no-index", "-q", wheel)
    where = call(py, "-c", "import warp_sph, warp_sph.post.flow_map, warp_sph.render.views; print(warp_sph.__file__)",
                 cwd=work)
    assert where.strip().startswith(str(venv)), where  # the wheel's copy, not a source tree's
    call(venv / "bin" / "warp-sph", "run", "dam_break_2d", "--device", "cpu", "--resolution", "10", "--t-end",
         "0.01", "--quiet", "--out", "r", cwd=work)
    assert (work / "r" / "summary.json").is_file() and (work / "r" / "snapshot_00000.h5").is_file()
