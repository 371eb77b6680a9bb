#!/usr/bin/env bash
# The full RK4 step on dam_break_3d at 8M: the Verlet list's skin (0.05 / 0.1 / 0.2 R) against the one-loop kernels over the hash grid; per-pass ms, pairs/s, list rebuilds per step, bytes/particle (docs/performance.md#throughput)
# priority: 3
set -uo pipefail
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/card.txt"
timeout -k 10 400 python3 benchmarks/speed/bench_step.py --device cuda --sizes 8e6 --steps 10 \
  --paths hashgrid,verlet,verlet_skin05,verlet_skin20 --json "$OUT/bench_step_skins_8M.json" 2>&1 \
  | grep -v "^Module" > "$OUT/bench_step_skins_8M.log"
tail -7 "$OUT/bench_step_skins_8M.log"
