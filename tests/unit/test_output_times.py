"""Output times with a fixed step: the run reaches each output time without an extra sliver step (a float32 dt summed
in float64 misses the target by ~N 1e-8 dt after N steps; with a tolerance of 1e-6 dt that cost one more step of
~1e-9 s per output)."""
import numpy as np

import warp_sph as ws
from warp_sph import scenes


def test_fixed_step_outputs_take_no_sliver_steps():
    probe = ws.Simulation(scenes.load("hydrostatic_2d", resolution=6), device="cpu", quiet=True)
    probe.advance(1)
    # a step well inside the adaptive one whose float32 rounding is large (relative error ~5e-8)
    cand = 0.37 * probe.dt * (1.0 + 1e-7 * np.arange(40))
    err = np.abs(cand.astype(np.float32).astype(np.float64) / cand - 1.0)
    dt = float(cand[np.argmax(err)])
    assert err.max() > 3e-8
    n = 100  # steps per output: the float32 sum misses each output time by n * 3e-8 dt or more
    sim = ws.Simulation(scenes.load("hydrostatic_2d", resolution=6, model={"dt": dt}), device="cpu", quiet=True)
    times = []
    sim.run(t_end=3 * n * dt, output_every=n * dt, callback=lambda s: times.append(s.time))
    assert sim.step_count == 3 * n  # 3 outputs of n steps each, no step added
    assert len(times) == 4
    for k, t in enumerate(times):
        assert abs(t - n * k * dt) < 1e-3 * dt
