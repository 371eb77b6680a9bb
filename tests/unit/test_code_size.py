"""Short modules and short functions: no function (nested ones included, each counted from its def line to its last
line) longer than 150 lines and no module longer than 600 lines under kernels/ and warp_sph/, read with ast."""
import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FOLDERS = ("kernels", "warp_sph")
MAX_FUNCTION_LINES = 150
MAX_MODULE_LINES = 600


def _sources():
    for folder in FOLDERS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(ROOT, folder)):
            dirnames[:] = [d for d in dirnames if d != "__pycache__"]
            for f in sorted(filenames):
                if f.endswith(".py"):
                    path = os.path.join(dirpath, f)
                    yield os.path.relpath(path, ROOT).replace(os.sep, "/"), path


def test_the_walk_finds_the_packages():
    names = {rel for rel, _ in _sources()}
    assert "kernels/passes.py" in names and "warp_sph/solver.py" in names


def test_no_function_longer_than_150_lines():
    long = []
    for rel, path in _sources():
        tree = ast.parse(open(path, encoding="utf-8").read(), path)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{rel}:{node.lineno} {node.name} ({n} lines)")
    assert not long, "functions longer than 150 lines:\n" + "\n".join(long)


def test_no_module_longer_than_600_lines():
    long = []
    for rel, path in _sources():
        with open(path, encoding="utf-8") as f:
            n = sum(1 for _ in f)
        if n > MAX_MODULE_LINES:
            long.append(f"{rel} ({n} lines)")
    assert not long, "modules longer than 600 lines:\n" + "\n".join(long)
