"""``warp-sph render RUN_DIR``: PNG frames of a run from its HDF5 snapshots or its USD stage (RUN_DIR/usd).

Views (3D runs; a 2D run has the slice view only):
    iso       3D view: Q iso-surface coloured by |u| (opaque), free surface (water shading), tank walls (glass),
              colour bar of |u|                                                        (seed Figs. 4-5)
    slice     mid-plane maps of |u| and of the vorticity component normal to the plane (render/slices.py)
                                                                                       (seed Figs. 2-3)
    air       3D view of the air particles (phase != 0) as spheres coloured by |u|, walls as glass (seed Figs. 7-8)
    leonardo  top view of the pool in the Leonardo style (render/leonardo.py): the free surface and walls in ink
              and hatching, air particles at the surface as ink circles                (seed Fig. 9)
--style leonardo draws the iso and air views in the same ink style.  Output: OUT/VIEW/VIEW_K.png (K = the
snapshot's output index; slices: OUT/slice/slice_speed_K.png, slice_vorticity_K.png), OUT = RUN_DIR/render.
The ray-cast image fills the PNG pixel for pixel (exactly --width x --height); its title and colour bar are drawn
over it with matplotlib (render/figure.py, the `charts` extra), as are the slice maps.

Geometry per frame: with source "usd" the meshes and points of the stage at time code K (no re-meshing); with
"hdf5" the iso-surfaces are extracted from the snapshot (render/iso.py, grid spacing dx) and the walls once per run.
The camera: --eye/--look-at (CLI), else the stage's /World/Camera (iso and air views; its field of view fitted to
the scene where the stage authors no focal length), else a fitted default.
"""
from __future__ import annotations

import math
import os
import sys
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from warp_sph.errors import ConfigError
from warp_sph.io.run_dir import check_one_scene, snapshot_files
from warp_sph.kernels.enums import Kind

from . import colormaps
from .figure import font_size, mpl_cmap, new_figure, require_matplotlib, save_figure
from .iso import IsoMesh, empty_mesh
from .raycast import GLASS, OPAQUE, WATER, Camera, Lighting, MeshPart, Renderer, Spheres, fit_camera

VIEWS = ("iso", "slice", "air", "leonardo")
STYLES = ("shaded", "leonardo")
SOURCES = ("auto", "usd", "hdf5")
WALL_COLOUR = (0.62, 0.62, 0.60)
WALL_OPACITY = 0.15
BACKGROUND = (1.0, 1.0, 1.0)
TEXT = (0.1, 0.1, 0.1)


@dataclass
class RenderOptions:
    width: int = 1920
    height: int = 1080
    samples: int = 1
    cmap: str | None = None  # None: viridis for |u|, coolwarm for vorticity
    style: str = "shaded"
    q_iso: float = 200.0
    device: str = "cpu"
    camera: Camera | None = None
    shadows: bool = False
    vrange: tuple | None = None
    fields: tuple = ("speed", "vorticity")


@dataclass
class FrameData:
    """What the views draw of one output frame."""

    index: int
    time: float
    scene: str
    dim: int
    dx: float
    up: int  # axis index of "up" (against gravity)
    lo: np.ndarray
    hi: np.ndarray
    meshes: dict = field(default_factory=dict)  # Q, free_surface, walls: IsoMesh (walls may be None)
    water: tuple = (np.zeros((0, 3), np.float32), np.zeros(0, np.float32))  # (x, |u|)
    air: tuple = (np.zeros((0, 3), np.float32), np.zeros(0, np.float32))
    stage_camera: Camera | None = None
    snap: dict | None = None  # the HDF5 snapshot (slice view)
    q_iso: float | None = None  # the Q level of the meshes (stage's; None: RenderOptions.q_iso)


# ---------------------------------------------------------------------------------------------- frame selection
def parse_frames(spec, available):
    """Frame indices from --frames: all, first, last, K, K1,K2,..., A:B or A:B:S (B exclusive), among `available`."""
    avail = sorted(available)
    s = str(spec).strip().lower()
    if s == "all":
        return avail
    if s in ("first", "last"):
        return [avail[0] if s == "first" else avail[-1]]
    try:
        if ":" in s:
            a, b, *st = (p.strip() for p in s.split(":"))
            if len(st) > 1:
                raise ValueError
            lo = int(a) if a else avail[0]
            hi = int(b) if b else avail[-1] + 1
            step = int(st[0]) if st and st[0] else 1
            if step < 1:
                raise ValueError
            want = list(range(lo, hi, step))
        else:
            want = [int(p) for p in s.split(",") if p.strip()]
    except ValueError:
        raise ConfigError(f"--frames must be all, first, last, K, K1,K2,... or A:B[:S], got {spec!r}") from None
    missing = [k for k in want if k not in avail] if ":" not in s else []
    if missing:
        raise ConfigError(f"--frames {spec}: no frame {missing[0]} in the run (frames {avail[0]}..{avail[-1]})")
    got = [k for k in want if k in set(avail)]
    if not got:
        raise ConfigError(f"--frames {spec}: selects none of the run's frames ({avail[0]}..{avail[-1]})")
    return got


def snapshot_index(run_dir):
    """{K: path} of RUN_DIR/snapshot_K.h5."""
    if not os.path.isdir(run_dir):
        raise ConfigError(f"RUN_DIR {run_dir}: not a folder")
    found = snapshot_files(run_dir)
    if found:
        check_one_scene(run_dir, found)  # files of another run copied in: refused, naming them
    return dict(found)


def stage_path(run_dir):
    for ext in ("usdc", "usda"):
        p = os.path.join(run_dir, "usd", f"run.{ext}")
        if os.path.isfile(p):
            return p
    return None


# ---------------------------------------------------------------------------------------------- frame sources
def _up_axis(gravity, dim):
    g = np.asarray(gravity, float)
    if dim == 2:
        return 1
    return int(np.argmax(np.abs(g))) if np.any(g != 0) else 2


class HDF5Source:
    """Frames from the snapshots: iso-surfaces extracted here, the walls' mesh once."""

    def __init__(self, run_dir, opts: RenderOptions):
        self.paths = snapshot_index(run_dir)
        if not self.paths:
            raise ConfigError(f"RUN_DIR {run_dir}: no snapshot_*.h5 files")
        self.opts = opts
        self._walls = None

    def frames(self):
        return sorted(self.paths)

    def load(self, k, need_meshes=True) -> FrameData:
        from warp_sph.io.hdf5 import read_snapshot

        snap = read_snapshot(self.paths[k])
        fd = frame_from_snapshot(snap, k)
        if need_meshes and fd.dim == 3:
            from .iso import snapshot_surfaces, wall_mesh

            if "Q" not in snap:
                from warp_sph.post.diagnostics import diagnostics_from_snapshot

                snap.update(diagnostics_from_snapshot(snap, self.opts.device))
            fd.meshes = snapshot_surfaces(snap, self.opts.q_iso, device=self.opts.device)
            kind = np.asarray(snap["kind"])
            if self._walls is None and np.any(kind != 0):
                self._walls = wall_mesh(snap, device=self.opts.device)
            fd.meshes["walls"] = self._walls
        return fd


def frame_from_snapshot(snap, k) -> FrameData:
    """FrameData of a snapshot without meshes: particles split by phase, bounds, up axis."""
    dim = int(snap["dim"])
    x = np.asarray(snap["x_full"], np.float32)
    v = np.asarray(snap["v"], np.float32)
    speed = np.linalg.norm(v, axis=1)
    kind, phase = np.asarray(snap["kind"]), np.asarray(snap["phase"])
    w, a = (kind == Kind.FLUID) & (phase == 0), (kind == Kind.FLUID) & (phase != 0)
    return FrameData(k, float(snap["time"]), str(snap.get("scene", "")), dim, float(snap["dx"]),
                     _up_axis(snap.get("gravity", (0, 0, -9.81)), dim), x.min(axis=0), x.max(axis=0),
                     {"Q": empty_mesh(), "free_surface": empty_mesh(), "walls": None},
                     (x[w], speed[w]), (x[a], speed[a]), None, snap)


class UsdSource:
    """Frames from the USD stage of the run (render/usd.py layout); the snapshot of the same index, where present,
    gives the slice view and the time."""

    def __init__(self, run_dir, opts: RenderOptions):
        from pxr import Usd

        self.path = stage_path(run_dir)
        if self.path is None:
            raise ConfigError(f"RUN_DIR {run_dir}: no USD stage usd/run.usdc (write one with `warp-sph post "
                              f"{run_dir} --usd`) ")
        self.stage = Usd.Stage.Open(self.path)
        if not self.stage or not self.stage.GetPrimAtPath("/World"):
            raise ConfigError(f"{self.path}: not a warp-sph USD stage (no /World)")
        self.snaps = snapshot_index(run_dir)
        self.opts = opts
        info = self.stage.GetRootLayer().customLayerData.get("warp_sph", {})
        self.dx = float(info.get("dx", 0.0))
        self.interval = float(info.get("output_interval", 1.0))
        self.scene = str(info.get("scene", ""))
        self.q_iso = float(info["q_iso"]) if "q_iso" in info else None
        clips = self.stage.GetPrimAtPath("/World").GetMetadata("clips") or {}
        times = clips.get("default", {}).get("times", [])
        self.codes = sorted(int(round(t[0])) for t in times)
        if not self.codes:
            raise ConfigError(f"{self.path}: the stage holds no frames")

    def frames(self):
        return self.codes

    def load(self, k, need_meshes=True) -> FrameData:
        from pxr import UsdGeom

        st, tc = self.stage, float(k)
        up = 2 if UsdGeom.GetStageUpAxis(st) == UsdGeom.Tokens.z else 1
        water, air = (_usd_points(st, p, tc) for p in ("/World/Water", "/World/Air"))
        snap = None
        if k in self.snaps:
            from warp_sph.io.hdf5 import read_snapshot

            snap = read_snapshot(self.snaps[k])
        dim = int(snap["dim"]) if snap is not None else 3
        meshes = {"Q": _usd_mesh(st, "/World/Iso/Q", tc), "free_surface": _usd_mesh(st, "/World/FreeSurface", tc),
                  "walls": _usd_mesh(st, "/World/Walls", tc)}
        allx = [water[0], air[0]] + [m.points for m in meshes.values() if m is not None and len(m.points)]
        allx = np.concatenate(allx) if allx else np.zeros((1, 3), np.float32)
        if len(allx) == 0:
            allx = np.zeros((1, 3), np.float32)
        dx = float(snap["dx"]) if snap is not None else self.dx
        time = float(snap["time"]) if snap is not None else k * self.interval
        return FrameData(k, time, self.scene, dim, dx, up, allx.min(axis=0), allx.max(axis=0), meshes, water, air,
                         _usd_camera(st, tc), snap, self.q_iso)


def _usd_points(stage, path, tc):
    from pxr import UsdGeom

    prim = stage.GetPrimAtPath(path)
    if not prim or not prim.IsA(UsdGeom.Points):
        return np.zeros((0, 3), np.float32), np.zeros(0, np.float32)
    pts = np.asarray(UsdGeom.Points(prim).GetPointsAttr().Get(tc) or [], np.float32).reshape(-1, 3)
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("speed")
    sp = np.asarray(pv.Get(tc), np.float32) if pv and pv.HasValue() else np.zeros(len(pts), np.float32)
    return pts, (sp if len(sp) == len(pts) else np.zeros(len(pts), np.float32))


def _usd_mesh(stage, path, tc):
    from pxr import UsdGeom

    prim = stage.GetPrimAtPath(path)
    if not prim or not prim.IsA(UsdGeom.Mesh):
        return None if path == "/World/Walls" else empty_mesh()
    m = UsdGeom.Mesh(prim)
    pts = np.asarray(m.GetPointsAttr().Get(tc) or [], np.float32).reshape(-1, 3)
    counts = np.asarray(m.GetFaceVertexCountsAttr().Get(tc) or [], np.int64)
    idx = np.asarray(m.GetFaceVertexIndicesAttr().Get(tc) or [], np.int64)
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("speed")
    sp = np.asarray(pv.Get(tc), np.float32) if pv and pv.HasValue() else np.zeros(len(pts), np.float32)
    if len(sp) != len(pts):
        sp = np.zeros(len(pts), np.float32)
    return IsoMesh(pts, _triangulate(counts, idx), sp)


def _triangulate(counts, idx):
    """Fan triangulation of USD polygons (faceVertexCounts, faceVertexIndices) -> (nt, 3) int32."""
    if len(counts) == 0:
        return np.zeros((0, 3), np.int32)
    if np.all(counts == 3):
        return idx.reshape(-1, 3).astype(np.int32)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    tris = [np.stack([np.full(c - 2, idx[s]), idx[s + 1:s + c - 1], idx[s + 2:s + c]], axis=1)
            for s, c in zip(start, counts, strict=True) if c >= 3]
    return np.concatenate(tris).astype(np.int32) if tris else np.zeros((0, 3), np.int32)


def _usd_camera(stage, tc):
    from pxr import Gf, UsdGeom

    prim = stage.GetPrimAtPath("/World/Camera")
    if not prim or not prim.IsA(UsdGeom.Camera):
        return None
    cam = UsdGeom.Camera(prim)
    gc = cam.GetCamera(tc)
    M = gc.transform
    eye = np.array(M.Transform(Gf.Vec3d(0, 0, 0)))
    fwd = np.array(M.TransformDir(Gf.Vec3d(0, 0, -1)))
    up = np.array(M.TransformDir(Gf.Vec3d(0, 1, 0)))
    fov = float(gc.GetFieldOfView(Gf.Camera.FOVVertical)) if cam.GetFocalLengthAttr().HasAuthoredValue() else 0.0
    return Camera(tuple(eye), tuple(eye + fwd / np.linalg.norm(fwd)), tuple(up), fov)


# ---------------------------------------------------------------------------------------------- cameras
def _fit_fov(cam: Camera, lo, hi, aspect, margin=1.05):
    """cam with its vertical field of view fitted to the bounding sphere of [lo, hi] (when it has none)."""
    if cam.fov_y > 0:
        return cam
    c = 0.5 * (np.asarray(lo, float) + np.asarray(hi, float))
    rad = 0.5 * float(np.linalg.norm(np.asarray(hi, float) - np.asarray(lo, float))) * margin
    dist = float(np.linalg.norm(c - np.asarray(cam.eye, float)))
    half = math.asin(min(0.95, rad / max(dist, 1e-9)))
    if aspect < 1:
        half = math.atan(math.tan(half) / aspect)
    return replace(cam, fov_y=math.degrees(2 * half))


def perspective_camera(fd: FrameData, opts: RenderOptions) -> Camera:
    aspect = opts.width / opts.height
    if opts.camera is not None:
        return _fit_fov(opts.camera, fd.lo, fd.hi, aspect)
    if fd.stage_camera is not None:
        return _fit_fov(fd.stage_camera, fd.lo, fd.hi, aspect)
    up = np.zeros(3)
    up[fd.up] = 1.0
    d = -np.array([0.9, -1.6, 0.9]) if fd.up == 2 else -np.array([0.9, 0.9, 1.6])  # as render/usd.py's camera
    return fit_camera(fd.lo, fd.hi, d, up, 35.0, aspect)


def top_camera(fd: FrameData, opts: RenderOptions) -> Camera:
    """Orthographic, looking down (against up); image right = x, image up = the remaining horizontal axis."""
    if opts.camera is not None:
        return _fit_fov(opts.camera, fd.lo, fd.hi, opts.width / opts.height)
    h_axes = [a for a in range(3) if a != fd.up]
    right_axis, up_axis = h_axes[0], h_axes[1]
    lo, hi = np.asarray(fd.lo, float), np.asarray(fd.hi, float)
    c = 0.5 * (lo + hi)
    ext_r, ext_u = hi[right_axis] - lo[right_axis], hi[up_axis] - lo[up_axis]
    height = 1.05 * max(ext_u, ext_r * opts.height / opts.width, 1e-6)
    eye = c.copy()
    eye[fd.up] = hi[fd.up] + 2.0 * max(ext_r, ext_u, hi[fd.up] - lo[fd.up])
    img_up = np.zeros(3)
    img_up[up_axis] = 1.0
    if fd.up == 1:  # y up: looking down -y with image up = -z keeps x to the right
        img_up[up_axis] = -1.0
    return Camera(tuple(eye), tuple(c), tuple(img_up), 0.0, ortho_height=height)


# ---------------------------------------------------------------------------------------------- views
def _font_scale(height):
    """Integer line width / hatching scale of the Leonardo drawing."""
    return max(1, int(round(height / 400)))


def _speed_range(fd: FrameData, opts):
    if opts.vrange is not None:
        return float(opts.vrange[0]), float(opts.vrange[1])
    sp = np.concatenate([fd.water[1], fd.air[1]])
    vmax = float(sp.max()) if len(sp) else 1.0
    return 0.0, (vmax if vmax > 0 else 1.0)


def compose(img, title, title_at="top", colour=TEXT, bar=None):
    """A matplotlib figure of exactly the image's size holding the ray-cast image (H, W, 3) pixel for pixel, the
    title in its upper (or lower: title_at="bottom") left corner, and bar = (cmap, vmin, vmax, label): a colour bar
    with that label near the right edge."""
    H, W = img.shape[:2]
    fig = new_figure(W, H)
    rgb = np.rint(np.clip(np.nan_to_num(np.asarray(img, np.float32)), 0.0, 1.0) * 255.0).astype(np.uint8)
    fig.figimage(rgb, xo=0, yo=0, origin="upper", zorder=-1)  # uint8: drawn as it is, under the rest
    fs = font_size(H)
    em = fs / 72.0 * fig.dpi  # pixels
    pad_x, pad_y = 0.5 * em / W, 0.5 * em / H
    if title_at == "top":
        fig.text(pad_x, 1.0 - pad_y, title, ha="left", va="top", fontsize=fs, color=colour)
    else:
        fig.text(pad_x, pad_y, title, ha="left", va="bottom", fontsize=fs, color=colour)
    if bar is not None:
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        cmap, vmin, vmax, label = bar
        bw, bh = max(6, W // 80), max(20, int(0.45 * H))
        x0 = W - bw - int(5.0 * em)  # room for the tick labels and the label to its right
        cax = fig.add_axes((x0 / W, 0.5 - 0.5 * bh / H, bw / W, bh / H))
        cb = fig.colorbar(ScalarMappable(Normalize(vmin, vmax), mpl_cmap(cmap)), cax=cax)
        cb.set_label(label, fontsize=fs, color=colour)
        cb.ax.tick_params(labelsize=0.85 * fs, colors=colour)
    return fig


def _wall_part(fd, material=GLASS, opacity=WALL_OPACITY):
    w = fd.meshes.get("walls")
    if w is None or len(w.faces) == 0:
        return None
    return MeshPart(w.points, w.faces, WALL_COLOUR, material, opacity)


def _require_3d(fd, view):
    if fd.dim != 3:
        raise ConfigError(f"--view {view} needs a 3D run; this run is {fd.dim}D: use --view slice")


def render_iso(fd: FrameData, opts: RenderOptions):
    """(figure, info) of the iso view."""
    _require_3d(fd, "iso")
    cmap = opts.cmap or "viridis"
    vmin, vmax = _speed_range(fd, opts)
    q, fs = fd.meshes["Q"], fd.meshes["free_surface"]
    q_col = colormaps.apply(cmap, (q.speed - vmin) / (vmax - vmin))
    leo = opts.style == "leonardo"
    parts = [MeshPart(q.points, q.faces, q_col, OPAQUE),
             MeshPart(fs.points, fs.faces, (0.3, 0.55, 0.85), WATER if not leo else GLASS, 0.35),
             _wall_part(fd)]
    cam = perspective_camera(fd, opts)
    img, frame, secs = _draw(parts, None, cam, fd, opts)
    q_level = fd.q_iso if fd.q_iso is not None else opts.q_iso
    fig = compose(img, f"{fd.scene}  t = {fd.time:.4g} s  Q = {q_level:.3g} 1/s$^2$",
                  bar=None if leo else (cmap, vmin, vmax, "|u| [m/s]"))
    return fig, {"faces": q.n_faces + fs.n_faces, **secs}


def render_air(fd: FrameData, opts: RenderOptions):
    _require_3d(fd, "air")
    x, sp = fd.air
    if len(x) == 0:
        raise ConfigError("--view air: the run has no air particles (phase != 0); it is a single-phase run")
    cmap = opts.cmap or "viridis"
    vmin, vmax = _speed_range(fd, opts)
    spheres = Spheres(x, np.full(len(x), 0.5 * fd.dx, np.float32), colormaps.apply(cmap, (sp - vmin) / (vmax - vmin)))
    cam = perspective_camera(fd, opts)
    img, frame, secs = _draw([_wall_part(fd)], spheres, cam, fd, opts)
    fig = compose(img, f"{fd.scene}  t = {fd.time:.4g} s  air particles: {len(x)}",
                  bar=None if opts.style == "leonardo" else (cmap, vmin, vmax, "|u| [m/s]"))
    return fig, {"particles": len(x), **secs}


def render_leonardo(fd: FrameData, opts: RenderOptions):
    from .leonardo import INK, ink_circles, stylise

    _require_3d(fd, "leonardo")
    fs = fd.meshes["free_surface"]
    parts = [MeshPart(fs.points, fs.faces, (1.0, 1.0, 1.0), OPAQUE), _wall_part(fd, OPAQUE, 1.0)]
    cam = top_camera(fd, opts)
    f, r, u = cam.basis()
    light = 0.35 * u - 0.35 * r - 0.87 * f  # from above and the upper left: a flat pool stays light, slopes shade
    t0 = _time.perf_counter()
    R = Renderer(parts, None, opts.device)
    frame = R.render(cam, opts.width, opts.height, 1, Lighting(direction=tuple(light), ambient=0.25,
                                                               background=BACKGROUND))
    s = _font_scale(opts.height)
    px = cam.pixel_scale(frame.depth, opts.height)
    x, _ = fd.air
    circles = ink_circles(cam, opts.width, opts.height, x, np.full(len(x), 0.5 * fd.dx), frame, 3.0 * fd.dx,
                          opts.device, line_w=float(s)) if len(x) else None
    img = stylise(frame, px, s, circles, ambient=0.25, hatch_parts=(0,))  # hatch the water, outline the walls
    fig = compose(img, f"t = {fd.time:.4g} s", "bottom", INK)
    return fig, {"air_particles": len(x), "render_s": frame.seconds["render_s"],
                 "total_s": _time.perf_counter() - t0}


def _draw(parts, spheres, cam, fd, opts):
    """Ray cast the parts and spheres; shaded colour, or the Leonardo drawing with --style leonardo."""
    t0 = _time.perf_counter()
    R = Renderer(parts, spheres, opts.device)
    up = np.zeros(3)
    up[fd.up] = 1.0
    frame = R.render(cam, opts.width, opts.height, opts.samples,
                     Lighting(background=BACKGROUND, shadows=opts.shadows, world_up=tuple(up)))
    img = frame.colour.copy()
    if opts.style == "leonardo":  # ink: the opaque parts drawn and hatched, every surface's outline in faint ink
        from .leonardo import edge_lines, stylise

        sc = _font_scale(opts.height)
        ctx = Renderer([replace(p, material=OPAQUE) for p in parts if p is not None], spheres, opts.device)
        fc = ctx.render(cam, opts.width, opts.height, 1, Lighting(background=BACKGROUND))
        faint = 0.45 * edge_lines(fc, cam.pixel_scale(fc.depth, opts.height), 1)
        img = stylise(frame, cam.pixel_scale(frame.depth, opts.height), sc, faint)
    return img, frame, {"render_s": frame.seconds["render_s"], "total_s": _time.perf_counter() - t0}


def render_slices(fd: FrameData, opts: RenderOptions):
    from .slices import slice_image

    if fd.snap is None:
        raise ConfigError(f"--view slice needs the HDF5 snapshot of frame {fd.index} (snapshot_{fd.index:05d}.h5)")
    out = {}
    for name in opts.fields:
        out[name] = slice_image(fd.snap, name, opts.width, opts.height, opts.cmap, opts.vrange, opts.device).figure
    return out


# ---------------------------------------------------------------------------------------------- driver
def render_run(run_dir, views=("all",), frames="all", out_dir=None, opts: RenderOptions | None = None,
               source="auto", quiet=True) -> dict:
    """Render the selected views of the selected frames of RUN_DIR into PNGs; returns {"files": [...],
    "seconds": {view: mean seconds per frame}, "skipped": [...]}."""
    import warp as wp

    from warp_sph.device import init_warp, resolve_device

    opts = opts or RenderOptions()
    _check_options(opts)
    require_matplotlib("warp-sph render")  # before any frame is drawn
    init_warp()
    resolve_device(opts.device)
    views = list(views)
    if "all" in views:
        views = list(VIEWS)
    for v in views:
        if v not in VIEWS:
            raise ConfigError(f"--view must be one of {', '.join(VIEWS + ('all',))}, got {v!r}")
    if source not in SOURCES:
        raise ConfigError(f"--source must be one of {', '.join(SOURCES)}, got {source!r}")
    explicit = set(views) if len(views) < len(VIEWS) else set()
    if source == "auto":
        source = "usd" if stage_path(run_dir) is not None and any(v != "slice" for v in views) else "hdf5"
    src = UsdSource(run_dir, opts) if source == "usd" else HDF5Source(run_dir, opts)
    ks = parse_frames(frames, src.frames())
    out_dir = out_dir or os.path.join(run_dir, "render")
    files, skipped, secs = [], [], {}
    with wp.ScopedDevice(opts.device):
        for k in ks:
            need = any(v != "slice" for v in views)
            fd = src.load(k, need_meshes=need)
            for v in views:
                if fd.dim != 3 and v != "slice":
                    if v in explicit:
                        _require_3d(fd, v)
                    skipped.append(f"{v} (2D run)")
                    continue
                if v == "air" and len(fd.air[0]) == 0:
                    if v in explicit:
                        render_air(fd, opts)  # raises the ConfigError
                    skipped.append("air (no air particles: single-phase run)")
                    continue
                t0 = _time.perf_counter()
                if v == "slice":
                    for name, fig in render_slices(fd, opts).items():
                        files.append(save_figure(fig, os.path.join(out_dir, "slice", f"slice_{name}_{k:05d}.png")))
                else:
                    fig, _info = {"iso": render_iso, "air": render_air, "leonardo": render_leonardo}[v](fd, opts)
                    files.append(save_figure(fig, os.path.join(out_dir, v, f"{v}_{k:05d}.png")))
                dt = _time.perf_counter() - t0
                secs.setdefault(v, []).append(dt)
                if not quiet:
                    print(f"[warp-sph render] frame {k} {v}: {dt:.3g} s -> {files[-1]}", flush=True)
    if skipped and not quiet:
        print("warp-sph render: skipped " + "; ".join(sorted(set(skipped))), file=sys.stderr)
    return {"files": files, "seconds": {v: float(np.mean(t)) for v, t in secs.items()}, "skipped": sorted(set(skipped)),
            "frames": ks, "source": source}


def _check_options(o: RenderOptions):
    for name, val in (("--width", o.width), ("--height", o.height), ("--samples", o.samples)):
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < 1:
            raise ConfigError(f"{name} must be a positive integer, got {val!r}")
    if o.width < 16 or o.height < 16:
        raise ConfigError(f"--width/--height must be at least 16 pixels, got {o.width}x{o.height}")
    if o.style not in STYLES:
        raise ConfigError(f"--style must be one of {', '.join(STYLES)}, got {o.style!r}")
    if o.cmap is not None:
        colormaps.table(o.cmap)
    if not (isinstance(o.q_iso, (int, float)) and math.isfinite(o.q_iso)):
        raise ConfigError(f"--q must be a finite number, got {o.q_iso!r}")
    if o.vrange is not None:
        lo, hi = o.vrange
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise ConfigError(f"--range must be LO,HI with finite HI > LO, got {o.vrange!r}")
