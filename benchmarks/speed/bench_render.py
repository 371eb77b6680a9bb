"""Time one frame of the offline renderer (the GPU target: a 1080p frame of a >= 1M-triangle iso-surface plus
>= 1M particles in < 2 s on the GPU).

    python benchmarks/speed/bench_render.py --device cuda                       # defaults: ~1.3M triangles, 1M particles
    python benchmarks/speed/bench_render.py --device cpu --side 16 --particles 2000 --width 192 --height 108   # CPU check

Scene (synthetic, deterministic): side^3 particles on a lattice of spacing dx carry a gyroid field
Q = sin(kx) cos(ky) + sin(ky) cos(kz) + sin(kz) cos(kx) (period `period` dx) with a 10% random perturbation; its
iso-surface Q = 0.3 is extracted by render/iso.py (Shepard-normalised grid sampling + Warp marching cubes at
spacing dx) and coloured by |u| = distance from the centre; beside it a random cloud of `particles` spheres
(radius dx / 2) coloured by height; a translucent "water" box surface around both.  Timed after a warm-up
frame (kernel compilation, BVH builds excluded from the frame time but reported): the ray-cast frame (kernel +
synchronise) and its device-to-host copy, then the frame with --samples and --shadows as given.  Prints JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time

import numpy as np
import warp as wp


def build_scene(side, period, particles, device, seed=0):
    from warp_sph.post.sampling import ParticleField
    from warp_sph.render import colormaps
    from warp_sph.render.iso import iso_surfaces
    from warp_sph.render.raycast import GLASS, OPAQUE, MeshPart, Spheres

    rng = np.random.default_rng(seed)
    dx = 1.0 / side
    g = (np.arange(side) + 0.5) * dx
    X = np.stack([a.ravel() for a in np.meshgrid(g, g, g, indexing="ij")], axis=1).astype(np.float32)
    k = 2 * math.pi / (period * dx)
    x, y, z = (X[:, i] * k for i in range(3))
    Q = np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)
    Q = (Q + 0.1 * rng.standard_normal(len(Q))).astype(np.float32)
    speed = np.linalg.norm(X - 0.5, axis=1).astype(np.float32)
    t0 = time.perf_counter()
    pf = ParticleField(X, dx**3, 1.5 * dx, device, Q=Q, speed=speed)
    mesh = iso_surfaces(pf, dx, {"Q": ("Q", 0.3)})["Q"]
    wp.synchronize_device(device)
    t_iso = time.perf_counter() - t0
    col = colormaps.apply("viridis", mesh.speed / max(float(mesh.speed.max()), 1e-6))
    cloud = (rng.random((particles, 3)) * np.array([0.6, 1.0, 1.0]) + np.array([1.1, 0.0, 0.0])).astype(np.float32)
    spheres = Spheres(cloud, np.full(particles, 0.5 * dx, np.float32), colormaps.apply("coolwarm", cloud[:, 2]))
    box_p = np.array([[a, b, c] for a in (-0.05, 1.75) for b in (-0.05, 1.05) for c in (-0.05, 1.05)], np.float32)
    box_f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],
                      [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]], np.int32)
    parts = [MeshPart(mesh.points, mesh.faces, col, OPAQUE), MeshPart(box_p, box_f, (0.6, 0.6, 0.6), GLASS, 0.15)]
    return parts, spheres, {"iso_extract_s": t_iso, "triangles": int(mesh.n_faces), "particles": int(particles),
                            "lattice_particles": int(len(X)), "dx": dx}


def run(side=110, period=12.0, particles=1_000_000, width=1920, height=1080, samples=1, shadows=False, repeat=3,
        device="cpu"):
    from warp_sph.device import device_description, init_warp, resolve_device
    from warp_sph.render.raycast import Lighting, Renderer, fit_camera

    init_warp()
    dev = resolve_device(device)
    with wp.ScopedDevice(dev):
        # warm-up: compile the sampling, marching-cubes and ray-casting kernels on a tiny scene
        p0, s0, _ = build_scene(8, 4.0, 16, dev)
        cam0 = fit_camera((0, 0, 0), (1.7, 1, 1), (-0.6, 1.0, -0.5), (0, 0, 1), 35.0, 16 / 9)
        Renderer(p0, s0, dev).render(cam0, 32, 18, 1, Lighting(shadows=shadows))
        parts, spheres, info = build_scene(side, period, particles, dev)
        t0 = time.perf_counter()
        r = Renderer(parts, spheres, dev)
        wp.synchronize_device(dev)
        info["bvh_build_s"] = time.perf_counter() - t0
        cam = fit_camera(*r.bounds(), (-0.6, 1.0, -0.5), (0, 0, 1), 35.0, width / height)
        light = Lighting(shadows=shadows)
        r.render(cam, width, height, samples, light)  # warm-up frame at full size
        frames = [r.render(cam, width, height, samples, light) for _ in range(max(1, repeat))]
    render = [f.seconds["render_s"] for f in frames]
    readback = [f.seconds["readback_s"] for f in frames]
    hit = float(np.mean(frames[-1].part >= 0))
    info.update({"device": device_description(dev), "width": width, "height": height, "samples": samples,
                 "shadows": shadows, "frame_render_s": float(np.median(render)),
                 "frame_render_min_s": float(np.min(render)), "frame_readback_s": float(np.median(readback)),
                 "frame_total_s": float(np.median(render) + np.median(readback)), "pixels_hit_fraction": hit,
                 "host": platform.node(), "date": time.strftime("%Y-%m-%d %H:%M:%S")})
    return info, frames[-1]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--device", default="cuda")
    p.add_argument("--side", type=int, default=110, help="lattice particles per side of the gyroid box (side^3)")
    p.add_argument("--period", type=float, default=12.0, help="gyroid period in lattice spacings")
    p.add_argument("--particles", type=int, default=1_000_000, help="spheres in the random cloud")
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--samples", type=int, default=1)
    p.add_argument("--shadows", action="store_true")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--png", help="write the last frame to this PNG")
    p.add_argument("--json", help="also write the result to this file")
    a = p.parse_args(argv)
    if a.png:  # before the run: without matplotlib, one line instead of a traceback after it
        from warp_sph.render.figure import require_matplotlib

        require_matplotlib("bench_render.py --png")
    info, frame = run(a.side, a.period, a.particles, a.width, a.height, a.samples, a.shadows, a.repeat, a.device)
    if a.png:
        from warp_sph.render.figure import write_image

        write_image(a.png, frame.colour, "bench_render.py --png")
    s = json.dumps(info, indent=2)
    print(s)
    if a.json:
        with open(a.json, "w") as f:
            f.write(s + "\n")
    return info


if __name__ == "__main__":
    from warp_sph.errors import ConfigError

    try:
        main(sys.argv[1:])
    except ConfigError as e:  # e.g. --png without matplotlib: one line, exit 2
        print(f"bench_render: error: {e}", file=sys.stderr)
        sys.exit(2)
