"""Option text -> values: numbers (each a ConfigError naming its option), --set (Model fields and scene parameters)
and --perf (a warp_sph.Performance)."""
from __future__ import annotations

import dataclasses
import difflib
import inspect
import math

from warp_sph.errors import ConfigError

_TRUE = ("true", "yes", "on")
_FALSE = ("false", "no", "off")


def positive(option, text):
    """Parse a positive finite number given to `option` (int if it is written as one), else a ConfigError naming the
    option."""
    t = str(text).strip()
    try:
        val = int(t)
    except ValueError:
        try:
            val = float(t)
        except ValueError:
            raise ConfigError(f"{option} must be a positive number, got {text!r}") from None
    if not math.isfinite(val) or val <= 0:
        raise ConfigError(f"{option} must be a positive number, got {text!r}")
    return val


def positive_int(option, text):
    val = positive(option, text)
    if not isinstance(val, int):
        raise ConfigError(f"{option} must be a positive integer, got {text!r}")
    return val


def finite(option, text):
    try:
        val = float(text)
    except (TypeError, ValueError):
        raise ConfigError(f"{option} must be a number, got {text!r}") from None
    if not math.isfinite(val):
        raise ConfigError(f"{option} must be a finite number, got {text!r}")
    return val


def vector(option, text, n=3):
    try:
        vals = tuple(float(c) for c in str(text).strip("()[] ").split(","))
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{option} must be {n} comma-separated numbers, got {text!r}")
    return vals


def parse_scene_value(text: str):
    """A scene parameter value: int, then float, then a boolean word, then comma-separated numbers (a tuple, for
    vector parameters such as dam_break_3d's column=0.4,0.6,0.6), else the string itself."""
    t = text.strip()
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    if t.lower() in _TRUE:
        return True
    if t.lower() in _FALSE:
        return False
    if "," in t:
        try:
            return tuple(float(c) for c in t.strip("()[]").split(","))
        except ValueError:
            pass
    return t


def scene_parameters(scene_name: str) -> dict:
    """The parameters (name -> default) that scene `scene_name` accepts through --set."""
    from warp_sph import scenes

    sig = inspect.signature(scenes.module(scene_name).build)
    return {
        k: (p.default if p.default is not inspect.Parameter.empty else None)
        for k, p in sig.parameters.items()
        if k not in ("resolution", "model_overrides") and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }


def split_settings(scene_name: str, settings):
    """Split ``--set key=value`` strings into (Model overrides, scene parameters), values parsed."""
    from warp_sph import scenes
    from warp_sph.model import Model, coerce_model_value

    model_fields = Model.field_names()
    scene_params = scene_parameters(scene_name)
    # scene parameters that shadow a Model field of the same name (davinci_jet's phases=1|2)
    scene_first = set(getattr(scenes.module(scene_name), "SCENE_FIRST", ()))
    model, params = {}, {}
    for item in settings or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set expects key=value, got {item!r}")
        if key in model_fields and key not in scene_first:  # the Model field wins, unless the scene says otherwise
            model[key] = coerce_model_value(key, value)
        elif key in scene_params:
            params[key] = parse_scene_value(value)
        else:
            close = difflib.get_close_matches(key, model_fields + list(scene_params), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(
                f"--set {key}: unknown parameter {key!r}{hint}: it is neither a warp_sph.Model field nor a parameter "
                f"of scene {scene_name!r} (scene parameters: {', '.join(scene_params) or 'none'}; "
                f"Model fields: {', '.join(model_fields)})"
            )
    return model, params


def performance_settings(settings):
    """``--perf key=value`` strings as a warp_sph.Performance (None when there are none); values: true/false/none or
    numbers, each checked by Performance itself."""
    from warp_sph.performance import Performance

    if not settings:
        return None
    fields = [f.name for f in dataclasses.fields(Performance)]
    kw = {}
    for item in settings:
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep or not key:
            raise ConfigError(f"--perf expects key=value, got {item!r}")
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ConfigError(f"--perf {key}: unknown setting{hint}; warp_sph.Performance fields: {', '.join(fields)}")
        kw[key] = _perf_value(key, value)
    return Performance(**kw)


def _perf_value(key, value):
    low = value.lower()
    if low in ("true", "on", "yes"):
        return True
    if low in ("false", "off", "no"):
        return False
    if low in ("none", "auto"):
        return None
    try:
        return int(value)
    except ValueError:
        try:
            return float(value)
        except ValueError:
            raise ConfigError(f"--perf {key}: expected true, false, none or a number, got {value!r}") from None
