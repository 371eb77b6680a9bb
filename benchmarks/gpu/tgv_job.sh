#!/usr/bin/env bash
# One 3D Taylor-Green job on the GPU machine: bash benchmarks/gpu/tgv_job.sh N LES T_END
# (benchmarks/accuracy/tgv3d.py at N^3 with the closures LES = on|off|sigma|both|all to T_END; its JSON and chart,
# the log and a table naming the card under $OUT).
set -uo pipefail
n=$1; les=$2; te=$3
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/card.txt"
timeout -k 20 470 python3 benchmarks/accuracy/tgv3d.py --device cuda --resolution "$n" --les "$les" --t-end "$te" \
  --output-every 0.1 --out "$OUT" 2>&1 | grep -v "^Module" > "$OUT/tgv3d_$n.log"
grep "^\[tgv3d\]" "$OUT/tgv3d_$n.log"
echo "| card | N^3 | closure | eps_max error | t(eps_max) error |"
grep "^\[tgv3d\].*eps_max" "$OUT/tgv3d_$n.log" | sed -E "s/^\[tgv3d\] ([0-9]+)\^3 LES ([a-z]+):.*\(([-+0-9.]+%)\) at t = [0-9.]+ \(([-+0-9.]+)\).*/| $(head -1 "$OUT/card.txt" | cut -d, -f1) | \1 | \2 | \3 | \4 |/"
