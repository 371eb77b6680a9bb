"""A Warp ray caster (CPU and CUDA): triangle meshes (wp.Mesh + wp.mesh_query_ray) and spheres (wp.Bvh of their
bounding boxes + wp.bvh_query_ray, exact ray-sphere test), one primary ray per sample, front-to-back compositing
through translucent surfaces, Lambert + ambient shading, optional shadows.

Scene parts (one merged wp.Mesh; every face carries its part index):
    material OPAQUE       Lambert with the per-vertex colour (Q iso-surface coloured by |u|)
    material WATER        Fresnel-ish: opacity F(cos) = a0 + (1 - a0) (1 - cos)^5 (Schlick), colour = water tint
                          (Lambert) blended with a sky gradient by F, plus a Blinn-Phong highlight
    material GLASS        constant opacity (tank walls: what is behind them stays visible)
Spheres are opaque, Lambert with a per-sphere colour.

Outputs (Frame): the averaged colour, and from the centre sample of every pixel the G-buffer of the first surface
hit that is not GLASS (distance t along the unit ray, normal, part id: -1 background, 0.. mesh parts, SPHERES for
spheres, Lambert shade) that the Leonardo style draws its lines and hatching from.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import warp as wp

from warp_sph.errors import ConfigError

# forward-only kernels: no adjoints generated (this module's option; Warp's global config is left alone)
wp.set_module_options({"enable_backward": False})

OPAQUE, WATER, GLASS = wp.constant(0), wp.constant(1), wp.constant(2)
SPHERES = wp.constant(1000)  # part id of the spheres in the G-buffer
MAX_LAYERS = wp.constant(8)  # translucent surfaces a ray passes before it stops


# ---------------------------------------------------------------------------------------------- camera
@dataclass
class Camera:
    """Pinhole camera (vertical field of view fov_y [deg]) or orthographic (ortho_height [m] > 0)."""

    eye: tuple
    target: tuple
    up: tuple = (0.0, 0.0, 1.0)
    fov_y: float = 40.0
    ortho_height: float = 0.0

    def basis(self):
        """(forward, right, up) unit vectors; ConfigError if the view direction is degenerate."""
        e, t, u = (np.asarray(a, np.float64) for a in (self.eye, self.target, self.up))
        f = t - e
        if not np.all(np.isfinite(f)) or np.linalg.norm(f) == 0:
            raise ConfigError(f"camera: eye {tuple(e)} and look-at {tuple(t)} must differ")
        f /= np.linalg.norm(f)
        r = np.cross(f, u)
        if np.linalg.norm(r) < 1e-6:  # looking along up: pick another up
            r = np.cross(f, np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([1.0, 0.0, 0.0]))
        r /= np.linalg.norm(r)
        return f, r, np.cross(r, f)

    def focal_px(self, height):
        """Focal length in pixels of an image `height` pixels high (pinhole)."""
        return 0.5 * height / math.tan(math.radians(0.5 * self.fov_y))

    def project(self, pts, width, height):
        """Pixel coordinates (x right, y down, pixel centres at k + 1/2) and view depth of world points (N, 3)."""
        f, r, u = self.basis()
        d = np.asarray(pts, np.float64) - np.asarray(self.eye, np.float64)
        z, xr, yu = d @ f, d @ r, d @ u
        if self.ortho_height > 0:
            s = height / self.ortho_height
            px, py = 0.5 * width + xr * s, 0.5 * height - yu * s
        else:
            fp = self.focal_px(height)
            zz = np.where(z > 1e-12, z, np.nan)
            px, py = 0.5 * width + fp * xr / zz, 0.5 * height - fp * yu / zz
        return px, py, z

    def pixel_scale(self, depth, height):
        """World size of one pixel at view depth `depth`."""
        if self.ortho_height > 0:
            return np.full(np.shape(depth), self.ortho_height / height)
        return np.asarray(depth) / self.focal_px(height)


def fit_camera(lo, hi, direction, up, fov_y=35.0, aspect=16 / 9, margin=1.05, ortho=False) -> Camera:
    """A camera looking along `direction` at the centre of the box [lo, hi], far enough for the box's bounding
    sphere to fit the image (both axes)."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = 0.5 * (lo + hi)
    rad = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6) * margin
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    if ortho:
        return Camera(tuple(c - 4.0 * rad * d), tuple(c), tuple(up), fov_y, ortho_height=2.0 * rad / min(1.0, aspect))
    half = math.radians(0.5 * fov_y)
    half = min(half, math.atan(math.tan(half) * aspect))  # the narrower of the two axes
    dist = rad / math.sin(half)
    return Camera(tuple(c - dist * d), tuple(c), tuple(up), fov_y)


# ---------------------------------------------------------------------------------------------- scene
@dataclass
class MeshPart:
    """A triangle mesh with a colour per vertex and a material (OPAQUE, WATER, GLASS) and opacity (GLASS)."""

    points: np.ndarray
    faces: np.ndarray
    colours: np.ndarray
    material: int = OPAQUE
    opacity: float = 1.0


@dataclass
class Spheres:
    centres: np.ndarray
    radii: np.ndarray
    colours: np.ndarray


@dataclass
class Lighting:
    """Directional light (towards the light, world frame; None: from the camera's upper left), ambient fraction,
    background and sky colours, shadows on/off, water parameters."""

    direction: tuple | None = None
    ambient: float = 0.3
    background: tuple = (1.0, 1.0, 1.0)
    shadows: bool = False
    sky_horizon: tuple = (0.85, 0.90, 0.95)
    sky_zenith: tuple = (0.40, 0.58, 0.85)
    water_tint: tuple = (0.10, 0.35, 0.60)
    water_a0: float = 0.25
    world_up: tuple = (0.0, 0.0, 1.0)


@dataclass
class Frame:
    colour: np.ndarray  # (H, W, 3) float32 in [0, 1]
    depth: np.ndarray  # (H, W) distance of the first hit along the unit ray (inf: background)
    normal: np.ndarray  # (H, W, 3) unit normal of the first hit, facing the camera
    part: np.ndarray  # (H, W) int32: -1 background, mesh part index, or SPHERES
    shade: np.ndarray  # (H, W) Lambert factor max(0, n.l) of the first hit
    seconds: dict = field(default_factory=dict)


def vertex_normals(points, faces):
    """Area-weighted vertex normals (unit; (0, 0, 1) for isolated vertices)."""
    p = np.asarray(points, np.float64)
    n = np.zeros_like(p)
    if len(faces):
        a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
        fn = np.cross(b - a, c - a)
        for k in range(3):
            np.add.at(n, faces[:, k], fn)
    ln = np.linalg.norm(n, axis=1)
    n[ln == 0] = (0.0, 0.0, 1.0)
    ln[ln == 0] = 1.0
    return (n / ln[:, None]).astype(np.float32)


# ---------------------------------------------------------------------------------------------- kernels
@wp.func
def schlick_opacity(cos_i: float, a0: float):
    # Fresnel-ish opacity of the water surface: a0 + (1 - a0) (1 - cos)^5 (Schlick's approximation shape)
    m = 1.0 - wp.clamp(cos_i, 0.0, 1.0)
    return a0 + (1.0 - a0) * m * m * m * m * m


@wp.func
def lambert(n: wp.vec3, l: wp.vec3, ambient: float, lit: float):
    # ambient + (1 - ambient) max(0, n.l), the direct term scaled by the light's transmittance `lit`
    return ambient + (1.0 - ambient) * wp.max(0.0, wp.dot(n, l)) * lit


@wp.func
def ray_sphere(o: wp.vec3, d: wp.vec3, c: wp.vec3, r: float):
    # smallest t > 0 with |o + t d - c| = r (unit d), or -1
    oc = o - c
    b = wp.dot(oc, d)
    disc = b * b - (wp.dot(oc, oc) - r * r)
    t = float(-1.0)
    if disc >= 0.0:
        s = wp.sqrt(disc)
        t = -b - s
        if t <= 0.0:
            t = -b + s
            if t <= 0.0:
                t = -1.0
    return t


@wp.struct
class SceneArrays:
    mesh: wp.uint64
    has_mesh: int
    face_part: wp.array(dtype=wp.int32)
    part_material: wp.array(dtype=wp.int32)
    part_opacity: wp.array(dtype=float)
    vnormal: wp.array(dtype=wp.vec3)
    vcolour: wp.array(dtype=wp.vec3)
    tri: wp.array(dtype=wp.int32)
    bvh: wp.uint64
    has_spheres: int
    centre: wp.array(dtype=wp.vec3)
    radius: wp.array(dtype=float)
    scolour: wp.array(dtype=wp.vec3)


@wp.struct
class Hit:
    t: float
    part: int  # -1 none, mesh part, or SPHERES
    normal: wp.vec3
    colour: wp.vec3


@wp.func
def closest_hit(sc: SceneArrays, o: wp.vec3, d: wp.vec3, t_max: float):
    h = Hit()
    h.t = t_max
    h.part = -1
    if sc.has_mesh != 0:
        q = wp.mesh_query_ray(sc.mesh, o, d, t_max)
        if q.result:
            h.t = q.t
            h.part = sc.face_part[q.face]
            i0 = sc.tri[3 * q.face]
            i1 = sc.tri[3 * q.face + 1]
            i2 = sc.tri[3 * q.face + 2]
            w2 = 1.0 - q.u - q.v  # Warp: p = u p0 + v p1 + (1 - u - v) p2
            n = q.u * sc.vnormal[i0] + q.v * sc.vnormal[i1] + w2 * sc.vnormal[i2]
            if wp.length(n) < 1.0e-6:
                n = q.normal
            h.normal = wp.normalize(n)
            h.colour = q.u * sc.vcolour[i0] + q.v * sc.vcolour[i1] + w2 * sc.vcolour[i2]
    if sc.has_spheres != 0:
        bq = wp.bvh_query_ray(sc.bvh, o, d)
        j = int(0)
        best = int(-1)
        while wp.bvh_query_next(bq, j, h.t):
            t = ray_sphere(o, d, sc.centre[j], sc.radius[j])
            if t > 0.0 and t < h.t:
                h.t = t
                best = j
        if best >= 0:
            h.part = SPHERES
            h.normal = wp.normalize(o + h.t * d - sc.centre[best])
            h.colour = sc.scolour[best]
    if h.part >= 0 and wp.dot(h.normal, d) > 0.0:
        h.normal = -h.normal  # two-sided surfaces: the normal faces the ray
    return h


@wp.func
def transmittance(sc: SceneArrays, o: wp.vec3, l: wp.vec3, eps: float, a0: float):
    # fraction of the light reaching o along l: product of (1 - opacity) of the surfaces in between
    tr = float(1.0)
    p = o
    for _layer in range(MAX_LAYERS):
        h = closest_hit(sc, p, l, 1.0e30)
        if h.part < 0:
            break
        alpha = float(1.0)
        if h.part != SPHERES:
            m = sc.part_material[h.part]
            if m == WATER:
                alpha = schlick_opacity(wp.abs(wp.dot(h.normal, l)), a0)
            elif m == GLASS:
                alpha = sc.part_opacity[h.part]
        tr *= 1.0 - alpha
        if tr < 1.0e-3:
            tr = 0.0
            break
        p = p + (h.t + eps) * l
    return tr


@wp.kernel
def render_kernel(sc: SceneArrays, width: int, height: int, samples: int, seed: int,
                  eye: wp.vec3, fwd: wp.vec3, right: wp.vec3, up: wp.vec3, tan_half_y: float, ortho_h: float,
                  light: wp.vec3, ambient: float, shadows: int, background: wp.vec3, sky_h: wp.vec3, sky_z: wp.vec3,
                  world_up: wp.vec3, water_tint: wp.vec3, a0: float, eps: float,
                  colour_out: wp.array(dtype=wp.vec3), depth_out: wp.array(dtype=float),
                  normal_out: wp.array(dtype=wp.vec3), part_out: wp.array(dtype=wp.int32),
                  shade_out: wp.array(dtype=float)):
    tid = wp.tid()
    px = tid % width
    py = tid // width
    rng = wp.rand_init(seed, tid)
    aspect = float(width) / float(height)
    acc = wp.vec3(0.0)
    for s in range(samples):
        ox = float(0.5)
        oy = float(0.5)
        if s > 0:  # jittered sub-pixel positions; sample 0 is the pixel centre (the G-buffer's)
            ox = wp.randf(rng)
            oy = wp.randf(rng)
        sx = (2.0 * (float(px) + ox) / float(width) - 1.0)
        sy = (1.0 - 2.0 * (float(py) + oy) / float(height))
        o = eye
        d = fwd
        if ortho_h > 0.0:
            o = eye + (0.5 * ortho_h) * (sx * aspect * right + sy * up)
        else:
            d = wp.normalize(fwd + tan_half_y * (sx * aspect * right + sy * up))
        col = wp.vec3(0.0)
        trans = float(1.0)
        t_acc = float(0.0)
        for _layer in range(MAX_LAYERS):
            h = closest_hit(sc, o, d, 1.0e30)
            if h.part < 0:
                break
            p = o + h.t * d
            lit = float(1.0)
            if shadows != 0 and wp.dot(h.normal, light) > 0.0:
                lit = transmittance(sc, p + eps * h.normal, light, eps, a0)
            shade = lambert(h.normal, light, ambient, lit)
            alpha = float(1.0)
            c = h.colour * shade
            if h.part != SPHERES:
                m = sc.part_material[h.part]
                if m == WATER:
                    cos_i = wp.abs(wp.dot(h.normal, d))
                    alpha = schlick_opacity(cos_i, a0)
                    refl = d - 2.0 * wp.dot(d, h.normal) * h.normal
                    sky = wp.lerp(sky_h, sky_z, wp.clamp(wp.dot(refl, world_up), 0.0, 1.0))
                    f = (alpha - a0) / (1.0 - a0)
                    hv = wp.normalize(light - d)
                    spec = 0.6 * wp.pow(wp.max(0.0, wp.dot(h.normal, hv)), 80.0) * lit
                    c = wp.lerp(water_tint * shade, sky, f) + wp.vec3(spec)
                elif m == GLASS:
                    alpha = sc.part_opacity[h.part]
            gbuf = part_out[tid] < 0 and s == 0
            if gbuf and h.part != SPHERES:
                gbuf = sc.part_material[h.part] != GLASS  # the G-buffer sees through glass (the tank walls)
            if gbuf:
                depth_out[tid] = t_acc + h.t
                normal_out[tid] = h.normal
                part_out[tid] = h.part
                shade_out[tid] = wp.max(0.0, wp.dot(h.normal, light)) * lit
            col += trans * alpha * c
            trans *= 1.0 - alpha
            if trans < 1.0e-3:
                trans = 0.0
                break
            o = p + eps * d
            t_acc += h.t + eps
        col += trans * background
        acc += col
    acc = acc / float(samples)
    colour_out[tid] = wp.vec3(wp.clamp(acc[0], 0.0, 1.0), wp.clamp(acc[1], 0.0, 1.0), wp.clamp(acc[2], 0.0, 1.0))


# ---------------------------------------------------------------------------------------------- driver
class Renderer:
    """Upload a scene (mesh parts, spheres) once, render it from any camera.

    r = Renderer([MeshPart(...), ...], Spheres(...), device="cpu")
    frame = r.render(camera, width, height, samples=1, lighting=Lighting())"""

    def __init__(self, parts=(), spheres: Spheres | None = None, device="cpu"):
        import time

        t0 = time.perf_counter()
        self.device = wp.get_device(device) if isinstance(device, str) else device
        dev = self.device
        parts = [p for p in parts if p is not None]
        pts, tris, cols, fpart = [], [], [], []
        base = 0
        for k, p in enumerate(parts):
            f = np.asarray(p.faces, np.int32).reshape(-1, 3)
            if len(f) == 0:
                continue
            v = np.asarray(p.points, np.float32).reshape(-1, 3)
            pts.append(v)
            tris.append(f + base)
            cols.append(np.broadcast_to(np.asarray(p.colours, np.float32), v.shape))
            fpart.append(np.full(len(f), k, np.int32))
            base += len(v)
        self.parts = parts
        mats = np.array([p.material for p in parts] or [OPAQUE], np.int32)
        opac = np.array([p.opacity for p in parts] or [1.0], np.float32)
        sc = SceneArrays()
        sc.part_material = wp.array(mats, dtype=wp.int32, device=dev)
        sc.part_opacity = wp.array(opac, dtype=float, device=dev)
        self.n_faces = int(sum(len(t) for t in tris))
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        if self.n_faces:
            P = np.concatenate(pts)
            T = np.concatenate(tris)
            lo, hi = np.minimum(lo, P.min(0)), np.maximum(hi, P.max(0))
            self._points = wp.array(P, dtype=wp.vec3, device=dev)
            self._tri = wp.array(T.ravel(), dtype=wp.int32, device=dev)
            self.mesh = wp.Mesh(self._points, self._tri)
            sc.mesh, sc.has_mesh = self.mesh.id, 1
            sc.tri = self._tri
            sc.vnormal = wp.array(vertex_normals(P, T), dtype=wp.vec3, device=dev)
            sc.vcolour = wp.array(np.ascontiguousarray(np.concatenate(cols)), dtype=wp.vec3, device=dev)
            sc.face_part = wp.array(np.concatenate(fpart), dtype=wp.int32, device=dev)
        else:
            self.mesh = None
            sc.mesh, sc.has_mesh = wp.uint64(0), 0
            z3 = wp.zeros(1, dtype=wp.vec3, device=dev)
            sc.tri, sc.vnormal, sc.vcolour = wp.zeros(3, dtype=wp.int32, device=dev), z3, z3
            sc.face_part = wp.zeros(1, dtype=wp.int32, device=dev)
        self.n_spheres = 0 if spheres is None else len(spheres.centres)
        if self.n_spheres:
            c = np.ascontiguousarray(spheres.centres, np.float32).reshape(-1, 3)
            r = np.ascontiguousarray(np.broadcast_to(np.asarray(spheres.radii, np.float32), (len(c),)))
            if np.any(~(r > 0)):
                raise ConfigError("sphere radii must be positive")
            lo, hi = np.minimum(lo, (c - r[:, None]).min(0)), np.maximum(hi, (c + r[:, None]).max(0))
            sc.centre = wp.array(c, dtype=wp.vec3, device=dev)
            sc.radius = wp.array(r, dtype=float, device=dev)
            sc.scolour = wp.array(np.ascontiguousarray(np.broadcast_to(np.asarray(spheres.colours, np.float32),
                                                                       c.shape)), dtype=wp.vec3, device=dev)
            self._lowers = wp.array(c - r[:, None], dtype=wp.vec3, device=dev)
            self._uppers = wp.array(c + r[:, None], dtype=wp.vec3, device=dev)
            self.bvh = wp.Bvh(self._lowers, self._uppers)
            sc.bvh, sc.has_spheres = self.bvh.id, 1
        else:
            self.bvh = None
            sc.bvh, sc.has_spheres = wp.uint64(0), 0
            sc.centre = sc.scolour = wp.zeros(1, dtype=wp.vec3, device=dev)
            sc.radius = wp.zeros(1, dtype=float, device=dev)
        self.sc = sc
        self.lo, self.hi = lo, hi
        self.build_seconds = time.perf_counter() - t0

    def bounds(self):
        """(lo, hi) of everything in the scene (inf, -inf when empty)."""
        return self.lo, self.hi

    def render(self, camera: Camera, width: int, height: int, samples: int = 1, lighting: Lighting | None = None,
               seed: int = 0) -> Frame:
        import time

        width, height, samples = int(width), int(height), int(samples)
        if width < 1 or height < 1:
            raise ConfigError(f"--width and --height must be positive integers, got {width}x{height}")
        if samples < 1:
            raise ConfigError(f"--samples must be a positive integer, got {samples}")
        lt = lighting or Lighting()
        f, r, u = camera.basis()
        ldir = np.asarray(lt.direction, float) if lt.direction is not None else (0.5 * u - 0.35 * r - f)
        ldir = ldir / np.linalg.norm(ldir)
        size = float(np.linalg.norm(self.hi - self.lo)) if np.all(np.isfinite(self.hi - self.lo)) else 1.0
        eps = 1.0e-5 * max(size, 1e-6)
        n = width * height
        dev = self.device
        out = [wp.empty(n, dtype=wp.vec3, device=dev), wp.full(n, math.inf, dtype=float, device=dev),
               wp.zeros(n, dtype=wp.vec3, device=dev), wp.full(n, -1, dtype=wp.int32, device=dev),
               wp.zeros(n, dtype=float, device=dev)]
        v3 = lambda a: wp.vec3(*[float(x) for x in a])  # noqa: E731
        t0 = time.perf_counter()
        wp.launch(render_kernel, n, [self.sc, width, height, samples, int(seed), v3(camera.eye), v3(f), v3(r), v3(u),
                                     math.tan(math.radians(0.5 * camera.fov_y)), float(camera.ortho_height),
                                     v3(ldir), float(lt.ambient), int(bool(lt.shadows)), v3(lt.background),
                                     v3(lt.sky_horizon), v3(lt.sky_zenith), v3(lt.world_up), v3(lt.water_tint),
                                     float(lt.water_a0), eps], out, device=dev)
        wp.synchronize_device(dev)
        t1 = time.perf_counter()
        colour, depth, normal, part, shade = (a.numpy() for a in out)
        return Frame(colour.reshape(height, width, 3), depth.reshape(height, width), normal.reshape(height, width, 3),
                     part.reshape(height, width), shade.reshape(height, width),
                     {"build_s": self.build_seconds, "render_s": t1 - t0, "readback_s": time.perf_counter() - t1})
