"""Compile the CUDA kernels of the GPU benchmark runs ahead of time, on a machine without a GPU, into a Warp kernel
cache that travels to the device machine: there the call's time goes to the runs, not to NVRTC.

    WARP_CACHE_PATH=.gpu/kc_tgv python benchmarks/precompile_cuda.py --arch 90 --tgv
    WARP_CACHE_PATH=.gpu/kc_acc python benchmarks/precompile_cuda.py --arch 90 --accuracy full
    # on the device machine: cp -r .gpu/kc_tgv /tmp/kc; export WARP_CACHE_PATH=/tmp/kc

Each job builds its scene on the CPU (which creates its compile-time specialised kernels, and compiles them for the
CPU), takes two steps and a snapshot; then every Warp module holding kernels is compiled for sm_<arch> as CUBIN
with warp.compile_aot_module, into the same cache layout Warp looks up at load time.  Warp names a module's files
by the hash of its source and options, so the device finds them only if its Warp is the same version as here;
anything it does not find it compiles as usual.  CUBIN, not PTX: the device's driver (CUDA 13.0) is older than
the NVRTC inside the Warp 1.19 wheel (13.4), and then Warp itself chooses CUBIN.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import warp as wp

import warp_sph as ws

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def tgv_jobs(resolution=8):
    import tgv3d

    return [("taylor_green_3d", resolution, dict(tgv3d.LES[les])) for les in ("on", "off")]


def accuracy_jobs(mode):
    import accuracy

    jobs = []
    for case, (ladder, _length) in accuracy.LADDERS[mode].items():
        for v, model in accuracy.VARIANTS.items():
            jobs.append((case, ladder[0], dict(model)))
    return jobs


def build_and_step(name, resolution, model):
    """On the CPU: the scene, two steps and a snapshot (the kernels a run of it launches)."""
    import accuracy

    if name in accuracy.SCENE_BUILDERS:
        scene = accuracy.SCENE_BUILDERS[name](resolution=resolution, model=model)
    else:
        scene = ws.scenes.load(accuracy.SCENES.get(name, name), resolution=resolution, model=model)
    sim = ws.Simulation(scene, device="cpu", quiet=True)
    sim.advance(2)
    sim.snapshot()


def compile_all_modules(arch, done):
    """Every module with kernels, not compiled before (by hash), as sm_<arch> CUBIN; returns how many."""
    from warp._src.context import user_modules

    n = 0
    for name, m in list(user_modules.items()):
        if not m.kernels:
            continue
        key = (name, m.get_module_hash().hex())
        if key in done:
            continue
        try:
            wp.compile_aot_module(m, arch=arch, use_ptx=False)
        except RuntimeError as e:  # generic kernels without overloads only, say
            print(f"  skipped {name}: {str(e).splitlines()[0]}")
        done.add(key)
        n += 1
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", type=int, default=90, help="CUDA compute capability (90: H100 and H200)")
    ap.add_argument("--tgv", action="store_true", help="benchmarks/tgv3d.py, LES on and off")
    ap.add_argument("--accuracy", choices=("full", "quick", "tiny"), help="benchmarks/accuracy.py ladders")
    a = ap.parse_args(argv)
    if not os.environ.get("WARP_CACHE_PATH"):
        ap.error("set WARP_CACHE_PATH to the folder that will travel (the kernel cache to fill)")
    jobs = (tgv_jobs() if a.tgv else []) + (accuracy_jobs(a.accuracy) if a.accuracy else [])
    if not jobs:
        ap.error("name --tgv and/or --accuracy MODE")
    wp.init()
    done = set()
    for name, res, model in jobs:
        t0 = time.perf_counter()
        build_and_step(name, res, model)
        n = compile_all_modules(a.arch, done)
        print(f"{name} res {res} {model}: {n} modules compiled for sm_{a.arch} ({time.perf_counter() - t0:.0f} s)",
              flush=True)


if __name__ == "__main__":
    main()
