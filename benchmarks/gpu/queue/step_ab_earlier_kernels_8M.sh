#!/usr/bin/env bash
# The full RK4 step on dam_break_3d at 8M of this tree's CUDA default against the kernels before the one neighbour loop (commit 804ff13's hashgrid_old path: each pass its own hash-grid query, as the figures of 2026-12-22 ran them), the two trees alternating on the warm card (benchmarks/speed/ab_step.sh over the tarballs benchmarks/gpu/stage_gpu.sh puts in .gpu/one/ab; AB_DIR elsewhere); ms/step per tree (docs/performance.md#ab)
# priority: 3
set -uo pipefail
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/card.txt"
timeout -k 10 480 bash benchmarks/speed/ab_step.sh "${AB_DIR:-.gpu/one/ab}" 8e6 10 2 > "$OUT/ab_step_8M.log" 2>&1
tail -4 "$OUT/ab_step_8M.log"
