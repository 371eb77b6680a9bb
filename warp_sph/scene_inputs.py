"""What a Scene is given, checked and put in one form: vectors and point arrays (3 components, z = 0 in 2D), constant
velocities, and the fields given as a constant or a function f(X) evaluated at the particles (velocity, pressure,
wall velocity and mirror).  Each bad input is a ConfigError naming it."""
from __future__ import annotations

import numpy as np

from .errors import ConfigError


def as_vector(v, dim, name):
    """`v` (dim or 3 numbers) as a 3-vector of float64."""
    try:
        a = np.asarray(v, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a sequence of {dim} numbers, got {v!r}") from None
    if a.size == dim:
        a = np.concatenate([a, np.zeros(3 - dim)])
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be a sequence of {dim} finite numbers, got {v!r}")
    if dim == 2 and a[2] != 0.0:
        raise ConfigError(f"{name}: the z component must be 0 in 2D, got {v!r}")
    return a


def as_points(x, dim, name):
    """`x` ((N, dim) or (N, 3), N > 0, finite) as an (N, 3) float64 array."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] not in (dim, 3) or len(a) == 0:
        raise ConfigError(f"{name} must be a non-empty array of shape (N, {dim})")
    if a.shape[1] == 2:
        a = np.concatenate([a, np.zeros((len(a), 1))], axis=1)
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} contains non-finite values")
    return a


def check_constant_velocity(v, dim, name):
    """A constant velocity: dim finite numbers (a 3-vector in 2D must have a zero z component); None or a function
    pass (a function is evaluated at build, eval_field)."""
    if v is None or callable(v):
        return
    try:
        a = np.asarray(v, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be None, a vector of {dim} numbers or a function f(X), got {v!r}") from None
    if a.size not in (dim, 3) or (dim == 2 and a.size == 3 and a[2] != 0.0) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be None, a vector of {dim} finite numbers or a function f(X), got {v!r}")


def eval_field(f, pts, ncomp, name, dim):
    """The field `f` (None: zero, a constant, or f(X) of the (N, 3) points) at `pts`: (N, 1) for ncomp 1, else (N, 3),
    float64 and finite."""
    n = len(pts)
    if f is None:
        return np.zeros((n, ncomp))
    if callable(f):
        try:
            val = np.asarray(f(pts), dtype=np.float64)
        except Exception as e:  # a user's function failed: say which
            raise ConfigError(f"the {name} function raised {type(e).__name__}: {e}") from e
    else:
        val = np.asarray(f, dtype=np.float64)
    if ncomp == 1:
        val = np.broadcast_to(val.reshape(-1) if val.size == n else val, (n,)).reshape(n, 1)
    else:
        if val.ndim == 1 and val.size in (2, 3):
            val = np.concatenate([val, np.zeros(3 - val.size)])
            val = np.broadcast_to(val, (n, 3))
        elif val.ndim == 2 and val.shape == (n, 2):
            val = np.concatenate([val, np.zeros((n, 1))], axis=1)
        if val.shape != (n, 3):
            raise ConfigError(f"{name} must be a vector or a function returning shape (N, {dim})")
    if not np.all(np.isfinite(val)):
        raise ConfigError(f"{name} has non-finite values")
    return np.array(val, dtype=np.float64)
