"""Scene registry.  Each scene module defines ``build(resolution=None, **params) -> warp_sph.Scene`` and the module
attributes DESCRIPTION, DEFAULT_RESOLUTION, T_END (default end time), OUTPUT_EVERY, and PARAMS (its parameters).

A layer above the core: the scenes use the public API only (the `warp_sph` facade), and the core never imports them;
the CLI and the validation cases look them up here by name (``from warp_sph import scenes; scenes.load(name)``)."""
from __future__ import annotations

import importlib
import inspect
import json
import math

import warp_sph as ws
from warp_sph.errors import ConfigError

_SCENES = ["hydrostatic_2d", "taylor_green_2d", "dam_break_2d", "rotating_patch_2d", "poiseuille_2d", "dam_break_3d",
           "two_layer_hydrostatic_2d", "rayleigh_taylor_2d", "bubble_rise_2d", "dam_break_3d_two_phase", "channel_2d",
           "davinci_jet", "taylor_green_3d", "slug_impact_2d", "couette_2d", "standing_wave_2d",
           "lid_driven_cavity_2d", "elliptic_drop_2d"]


# scene parameters that are physical magnitudes wherever they appear (lengths, speeds, densities, gravity's magnitude,
# dimensionless groups): given a number, it must be positive and finite (gravity points down in every scene)
POSITIVE_PARAMS = frozenset({
    "g", "H", "H_J", "L", "a", "U", "V0", "speed", "c0", "U_max", "Re", "mach", "rho0", "rho_heavy", "rho_light", "nu",
    "omega", "R", "radius", "width", "height", "length", "tank_length", "pool_length", "pool_width", "pool_depth",
    "depth_ratio", "fall_height", "centre_height", "length_cells", "capacity_factor", "W",
})


def _check_positive(name, params):
    for k in sorted(set(params) & POSITIVE_PARAMS):
        v = params[k]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
        if not ok:
            raise ConfigError(f"scene {name!r}: parameter {k}={v!r}: must be a positive finite number"
                              + (" (g is the magnitude of gravity, pointing down)" if k == "g" else ""))


def _check_vectors(name, params, sig):
    """A vector parameter (a tuple default, e.g. dam_break_3d's column) must get as many finite numbers."""
    for k in sorted(params):
        default = sig.parameters[k].default
        if not isinstance(default, tuple):
            continue
        v = params[k]
        ok = isinstance(v, (tuple, list)) and len(v) == len(default) and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in v)
        if not ok:
            example = ",".join(f"{c:g}" for c in default)
            raise ConfigError(f"scene {name!r}: parameter {k}={v!r}: must be {len(default)} comma-separated numbers "
                              f"(default {example})")


def names():
    return list(_SCENES)


def module(name):
    if name not in _SCENES:
        raise ConfigError(f"unknown scene {name!r}; available: {', '.join(_SCENES)}")
    return importlib.import_module(f"warp_sph.scenes.{name}")


def load(name, resolution=None, model=None, **params):
    """Build scene `name` at `resolution` (scene-specific meaning, see `warp-sph list`).

    model: dict of warp_sph.Model overrides (or None).  Other keyword arguments are scene parameters."""
    mod = module(name)
    sig = inspect.signature(mod.build)
    accepted = {k for k in sig.parameters if k not in ("resolution", "model_overrides")}
    unknown = set(params) - accepted
    if unknown:
        raise ConfigError(f"scene {name!r} has no parameter(s) {sorted(unknown)}; it accepts {sorted(accepted)}")
    if resolution is not None and (isinstance(resolution, bool) or not isinstance(resolution, (int, float))
                                   or not math.isfinite(resolution) or resolution <= 0):
        raise ConfigError(f"resolution must be a positive number, got {resolution!r}")
    if model is not None:
        ws.Model.check_changes(model, f"scene {name!r}: model")
    _check_positive(name, params)
    _check_vectors(name, params, sig)
    where = f"scene {name!r} at resolution {resolution if resolution is not None else mod.DEFAULT_RESOLUTION}"
    try:
        scene = mod.build(resolution=resolution, model_overrides=dict(model or {}), **params)
    except MemoryError:
        raise ConfigError(f"{where}: not enough memory on this machine to build its particles; "
                          "use a smaller resolution") from None
    except ConfigError as e:
        msg = str(e)
        raise ConfigError(msg if msg.startswith(f"scene {name!r}") else f"{where}: {msg}") from None
    scene.load_arguments = load_arguments(name, resolution, model, params)
    return scene


def load_arguments(name, resolution=None, model=None, params=None) -> dict:
    """What scenes.load built a scene from, defaults filled in, as JSON values: {"scene", "resolution",
    "parameters" (every scene parameter), "model" (the Model overrides)}.  Recorded in the snapshots, so that a
    restart or resume can tell a changed parameter."""
    mod = module(name)
    sig = inspect.signature(mod.build)
    full = {k: p.default for k, p in sig.parameters.items()
            if k not in ("resolution", "model_overrides") and p.default is not inspect.Parameter.empty}
    full.update(params or {})
    args = {"scene": name, "resolution": resolution if resolution is not None else mod.DEFAULT_RESOLUTION,
            "parameters": full, "model": dict(model or {})}
    return json.loads(json.dumps(args, default=str))  # tuples as lists, as they come back from a file


def describe():
    out = []
    for n in _SCENES:
        m = module(n)
        out.append((n, m.DESCRIPTION, m.DEFAULT_RESOLUTION, m.T_END))
    return out
