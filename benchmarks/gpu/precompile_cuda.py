"""Compile the CUDA kernels of the GPU benchmark runs ahead of time, on a machine without a GPU, into a Warp kernel
cache that travels to the device machine: there the call's time goes to the runs, not to NVRTC.

    WARP_CACHE_PATH=DIR python benchmarks/gpu/precompile_cuda.py --arch 90 --tgv --accuracy full
    # on the device machine: the folder's contents in /tmp/kc, export WARP_CACHE_PATH=/tmp/kc
    # (benchmarks/gpu/stage_gpu.sh does both, with the Warp wheel that travels)

Each job runs the benchmark's own warm-up on the CPU, which creates its compile-time specialised kernels (and
compiles them for the CPU): accuracy.warm_up per (case, variant), a few tgv3d.run_one steps.  Then every Warp module
holding kernels is compiled for sm_<arch> as CUBIN with warp.compile_aot_module, into the same cache layout Warp
looks up at load time.  Warp names a module's files by the hash of its source and options, so the device finds
them only if its Warp is the same version as here; anything it does not find it compiles as usual.  CUBIN, not PTX:
the device's driver (CUDA 13.0) is older than the NVRTC inside the Warp 1.19 wheel (13.4), and then Warp itself
chooses CUBIN.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import warp as wp

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(_HERE, "..", "accuracy"), os.path.join(_HERE, "..", "speed")]  # tgv3d, accuracy, bench_step


def tgv_jobs(resolution=8):
    """(label, job): a few steps of benchmarks/accuracy/tgv3d.py's own run, LES on and off, on the CPU."""
    import tgv3d

    return [(f"tgv3d {resolution}^3 LES {les}",
             lambda les=les: tgv3d.run_one(resolution, les, "cpu", t_end=0.01, output_every=0.01))
            for les in ("on", "off")]


def accuracy_jobs(mode):
    """(label, job): benchmarks/accuracy/accuracy.py's warm-up of each (case, variant) at its ladder's first rung, on the CPU."""
    import accuracy

    return [(f"accuracy {case} {v} res {ladder[0]}",
             lambda case=case, v=v, res=ladder[0]: accuracy.warm_up(case, v, res, "cpu"))
            for case, (ladder, _length) in accuracy.LADDERS[mode].items() for v in accuracy.VARIANTS]


def davinci_jobs():
    """(label, job): a few steps of `warp-sph run davinci_jet` at H_J/dx = 5 on the CPU, output included (the kernels
    specialise on the physics switches, not on the resolution, so the H_J/dx = 20 run finds them too)."""
    import tempfile

    import warp_sph as ws
    from warp_sph import cli

    class CudaDefaults(ws.Simulation):  # the CPU run takes the CUDA defaults' kernels (the Verlet list, the reorder)
        def __init__(self, *args, **kw):
            kw["performance"] = kw.get("performance") or ws.Performance(neighbour_list=True, reorder_every=10)
            super().__init__(*args, **kw)

    def job():
        plain, ws.Simulation = ws.Simulation, CudaDefaults
        try:
            with tempfile.TemporaryDirectory() as d:
                cli.main(["run", "davinci_jet", "--resolution", "5", "--t-end", "0.004", "--output-every", "0.002",
                          "--out", d, "--device", "cpu", "--quiet"])
        finally:
            ws.Simulation = plain

    return [("davinci_jet res 5 (run + output)", job)]


def bench_step_jobs(paths):
    """(label, job): benchmarks/speed/bench_step.py at 2e4 particles, one step per path, on the CPU (dam_break_3d)."""
    import bench_step

    return [(f"bench_step {paths}", lambda: bench_step.main(["--device", "cpu", "--sizes", "2e4", "--steps", "1",
                                                              "--paths", paths]))]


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
        done.add(key)
        try:
            wp.compile_aot_module(m, arch=arch, use_ptx=False)
            n += 1
        except RuntimeError as e:  # generic kernels without overloads only, say
            print(f"  skipped {name}: {str(e).splitlines()[0]}")
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", type=int, default=90, help="CUDA compute capability (90: H100 and H200)")
    ap.add_argument("--tgv", action="store_true", help="benchmarks/accuracy/tgv3d.py, LES on and off")
    ap.add_argument("--accuracy", choices=("full", "quick", "tiny"), help="benchmarks/accuracy/accuracy.py ladders")
    ap.add_argument("--davinci", action="store_true", help="warp-sph run davinci_jet (single-phase)")
    ap.add_argument("--bench-step", metavar="PATHS", help="benchmarks/speed/bench_step.py with these --paths")
    a = ap.parse_args(argv)
    if not os.environ.get("WARP_CACHE_PATH"):
        ap.error("set WARP_CACHE_PATH to the folder that will travel (the kernel cache to fill)")
    jobs = ((tgv_jobs() if a.tgv else []) + (accuracy_jobs(a.accuracy) if a.accuracy else [])
            + (davinci_jobs() if a.davinci else []) + (bench_step_jobs(a.bench_step) if a.bench_step else []))
    if not jobs:
        ap.error("name --tgv, --accuracy MODE, --davinci and/or --bench-step PATHS")
    wp.init()
    done = set()
    for label, job in jobs:
        t0 = time.perf_counter()
        job()
        n = compile_all_modules(a.arch, done)
        print(f"{label}: {n} modules compiled for sm_{a.arch} ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
