"""summary.json is rewritten at every output (status "running"), so a run killed without warning keeps the metrics
and snapshots of each output it wrote; the end of the run writes the final status."""
import json
import os

import warp_sph as ws
from warp_sph import scenes
from warp_sph.sinks import SummarySink


def test_summary_at_each_output_then_final(tmp_path):
    seen = []
    out = str(tmp_path / "run")

    def look(sim):
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        seen.append((s["status"], len(s["metrics"]), len(s["snapshots"])))

    scene = scenes.load("hydrostatic_2d", resolution=8)
    sim = ws.Simulation(scene, device="cpu", out_dir=out, quiet=True)
    sim.run(t_end=0.02, output_every=0.01, callback=look)
    sim.write_summary()
    sim.close()
    # the callback runs after the built-in sinks: the file on disk already holds this output
    assert seen == [("running", k, k) for k in range(1, len(seen) + 1)] and len(seen) == 3
    with open(os.path.join(out, "summary.json")) as f:
        final = json.load(f)
    assert final["status"] == "ok" and len(final["metrics"]) == 3


def test_summary_sink_takes_particles_in_any_order():
    calls = []
    sink = SummarySink(lambda status: calls.append(status))
    sink.write({"time": 0.0})
    assert sink.any_order and calls == ["running"]
