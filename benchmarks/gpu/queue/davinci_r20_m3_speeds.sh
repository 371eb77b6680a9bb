#!/usr/bin/env bash
# The single-phase davinci_jet at H_J/dx = 20 to t = 1.0 s with the shifting's M3 term on (the old default) and off (the default): max |u| against the seed's ~4 m/s and the free-fall 4.0 m/s (8.9 m/s at 1.0 s with M3 on, H100 2026-12-22); figures for docs/davinci.md and docs/decisions/019-m3-off-with-m2.md
# priority: 2
set -uo pipefail
export PYTHONUNBUFFERED=1
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1); card=${card:-CPU}; echo "$card" > "$OUT/card.txt"
variants=("shifting_m3=true" "shifting_m3=false")
for v in "${variants[@]}"; do
  d=/tmp/dv_src_${v//[=.]/_}; rm -rf "$d"
  timeout -k 10 -s INT 150 python3 -m warp_sph.cli run davinci_jet --resolution "${RES:-20}" --t-end "${T_END:-1.0}" \
    --output-every "${OUTPUT_EVERY:-0.25}" --out "$d" --device "${DEV:-cuda}" --set "$v" --quiet > "$OUT/log_${v//[=.]/_}.txt" 2>&1
  echo "$v rc=$?" >> "$OUT/rc.txt"
  cp "$d/summary.json" "$OUT/summary_${v//[=.]/_}.json" 2>/dev/null
done
python3 - "$OUT" "$card" "${variants[@]}" <<'PY'
import json, sys
out, card, variants = sys.argv[1], sys.argv[2], sys.argv[3:]
print("| card | change | t [s] | max |u| [m/s] | pool drift [m] | steps | wall [s] |")
for v in variants:
    try:
        s = json.load(open(f"{out}/summary_{v.replace('=', '_').replace('.', '_')}.json"))
    except OSError:
        print(f"| {card} | {v} | no summary |"); continue
    for m in s.get("metrics") or []:
        m = m.get("metrics", m)
        print(f"| {card} | {v} | {m['time']:.2f} | {m['max_speed']:.2f} | {m['pool_level_drift']:+.4f} | {s.get('steps')} | {s.get('wall_seconds', 0):.0f} |")
PY
