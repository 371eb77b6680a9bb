#!/usr/bin/env bash
# The 3D Taylor-Green vortex at Re = 1600, 128^3, to t = 9.5, defaults and LES off with M3 off (decision 019): eps_max and t(eps_max) against the DNS, for docs/validation.md#tgv3d
# priority: 4
set -uo pipefail
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$OUT/card.txt"
timeout -k 20 470 python3 benchmarks/accuracy/tgv3d.py --device cuda --resolution 128 --les both --t-end 9.5 \
  --output-every 0.1 --out "$OUT" 2>&1 | grep -v "^Module" > "$OUT/tgv3d_128.log"
grep "^\[tgv3d\]" "$OUT/tgv3d_128.log"
echo "| card | N^3 | closure | eps_max error | t(eps_max) error |"
grep "^\[tgv3d\].*eps_max" "$OUT/tgv3d_128.log" | sed -E "s/^\[tgv3d\] ([0-9]+)\^3 LES ([a-z]+):.*\(([-+0-9.]+%)\) at t = [0-9.]+ \(([-+0-9.]+)\).*/| $(head -1 "$OUT/card.txt" | cut -d, -f1) | \1 | \2 | \3 | \4 |/"
