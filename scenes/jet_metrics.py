"""Time-series measures of a plunging jet (the paper's diagnostics of the Da Vinci jet), numpy on one snapshot.

    jet_water            fluid water that entered through an inlet: kind 0, phase 0, obid an inlet's index (the
                         solver keeps a particle's obid when it turns from inlet to fluid; a jet particle that later
                         crosses an outlet plane and comes back carries the outlet's index and is no longer counted)
    penetration_depth    pool level - the lowest z of jet water inside the pool plan [m] (< 0: not yet in the pool)
    ke_fraction          share of the fluid's kinetic energy sum 1/2 m |u|^2 carried by the particles with |omega|
                         above a threshold (the shear layers; the seed: "the rest of the domain remains almost at
                         rest")
    q_volume             sum of V_i = m_i / rho_i over the fluid particles with Q_i > Q_thr [m^3] (seed: Q = 200 1/s^2)
    mass_imbalance       (m(t) - m(0) - (m_in - m_out)) / m(0): the open boundaries' mass bookkeeping
"""
from __future__ import annotations

import json

import numpy as np

import warp_sph as ws

Q_THRESHOLD = 200.0  # [1/s^2] the seed's iso-value of Q


def inlet_indices(snap: dict, fallback=()) -> list:
    """Indices of the inlet boundaries, from the snapshot's open_boundaries JSON (else `fallback`)."""
    obs = snap.get("open_boundaries")
    if obs is None:
        return list(fallback)
    if isinstance(obs, (bytes, str)):
        obs = json.loads(obs)
    return [i for i, ob in enumerate(obs) if ob.get("kind") == "inlet"]


def jet_water(snap: dict, inlets) -> np.ndarray:
    """Boolean mask (N,) of the fluid water particles that entered through one of the inlets `inlets`."""
    kind, phase = np.asarray(snap["kind"]), np.asarray(snap["phase"])
    if "obid" not in snap or not len(inlets):
        return np.zeros(len(kind), bool)
    return (kind == ws.Kind.FLUID) & (phase == 0) & np.isin(np.asarray(snap["obid"]), np.asarray(list(inlets)))


def penetration_depth(z: np.ndarray, level: float) -> float:
    """level - min z [m] of the given (jet-water) heights; NaN for none."""
    return float(level - np.min(z)) if len(z) else float("nan")


def ke_fraction(mass, v, omega_norm, threshold) -> float:
    """sum_(|omega| > threshold) 1/2 m |u|^2 / sum 1/2 m |u|^2 (NaN when the fluid is at rest)."""
    ke = 0.5 * np.asarray(mass, np.float64) * np.sum(np.asarray(v, np.float64) ** 2, axis=1)
    tot = ke.sum()
    return float(ke[np.asarray(omega_norm) > threshold].sum() / tot) if tot > 0 else float("nan")


def q_volume(mass, rho, Q, threshold=Q_THRESHOLD) -> float:
    """sum of m_i / rho_i over the particles with Q_i > threshold [m^3]."""
    sel = np.asarray(Q) > threshold
    return float(np.sum(np.asarray(mass, np.float64)[sel] / np.asarray(rho, np.float64)[sel]))


def mass_imbalance(m_t: float, m_0: float, m_in: float, m_out: float) -> float:
    """(m(t) - m(0) - (m_in - m_out)) / m(0)."""
    return float((m_t - m_0 - (m_in - m_out)) / m_0) if m_0 > 0 else float("nan")
