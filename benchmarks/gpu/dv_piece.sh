#!/usr/bin/env bash
# One piece (at most WALL_S seconds of solver time) of a long davinci_jet run on the GPU machine.
#   bash benchmarks/gpu/dv_piece.sh RES PHASES T_END WALL_S [KEY=VALUE...]
# `warp-sph run --resume --wall-limit WALL_S` in $DVDIR (default /tmp/dv_RES_PHASES): continues the run from its
# checkpoint or last snapshot when there is one (a machine kept warm between calls keeps /tmp), else starts it; stops
# at the wall limit with a checkpoint, so the pieces add up to the uninterrupted run.  Back under $OUT (at most 8 files): card.txt, the piece's log, its
# summary.json, snapshot_stats.txt and, once per time of $FRAMES_AT reached (default "1.5 5.0"), frames_T.tar with
# the renders of $VIEWS (default "slice,iso") and a mid-plane slab of the snapshot (benchmarks/gpu/slab.py, with $SLAB_ARGS).  Table last.
set -uo pipefail
res=$1; ph=$2; te=$3; wall=$4; shift 4
out=${OUT:-gpu_out}; mkdir -p "$out"; d=${DVDIR:-/tmp/dv_${res}_${ph}}; mkdir -p "$d"
export PYTHONUNBUFFERED=1
card=$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1); card=${card:-CPU}; dev=${DEV:-cuda}; echo "$card" > "$out/card.txt"
sets=(); for kv in "$@"; do sets+=(--set "$kv"); done
for kv in ${PERF:-}; do sets+=(--perf "$kv"); done  # PERF="neighbour_list=false ...": speed settings
piece=$(ls "$d"/summary_piece_*.json 2>/dev/null | wc -l); piece=$((piece + 1))
t0=$(date +%s)
timeout -k 30 -s INT "$((wall + 120))" python3 -m warp_sph.cli run davinci_jet --resolution "$res" --t-end "$te" \
  --out "$d" --resume --wall-limit "$wall" --device "$dev" --output-every "${OUTPUT_EVERY:-0.25}" --set phases=$ph \
  "${sets[@]}" 2>&1 | grep -v "^Module" > "$out/log_piece_$piece.txt"
rc=${PIPESTATUS[0]}; t1=$(date +%s)
tail -15 "$out/log_piece_$piece.txt"
cp "$d/summary.json" "$d/summary_piece_$piece.json" 2>/dev/null && cp "$d/summary.json" "$out/summary_piece_$piece.json"
python3 benchmarks/studies/snapshot_stats.py "$d" --top 3 --last 3 > "$out/snapshot_stats.txt" 2>&1
for T in ${FRAMES_AT:-1.5 5.0}; do
  [ -f "$d/frames_$T.done" ] && continue
  snap=$(python3 - "$d" "$T" <<'PY'
import glob, sys, h5py
for p in sorted(glob.glob(sys.argv[1] + "/snapshot_*.h5")):
    with h5py.File(p, "r") as f:
        if abs(float(f.attrs["time"]) - float(sys.argv[2])) < 1e-6:
            print(p); break
PY
)
  [ -z "$snap" ] && continue
  k=$(basename "$snap" .h5 | sed 's/snapshot_0*//'); k=${k:-0}; fd=/tmp/frames_$T; rm -rf "$fd"; mkdir -p "$fd"
  python3 benchmarks/gpu/slab.py "$snap" "$fd/slab_y_mid.h5" ${SLAB_ARGS:-}
  python3 -m warp_sph.cli render "$d" --source hdf5 --view "${VIEWS:-slice,iso}" --frames "$k" --device "$dev" --out "$fd" --quiet
  tar -cf "$out/frames_$T.tar" -C /tmp "frames_$T" && touch "$d/frames_$T.done"
done
python3 - "$d/summary.json" "$card" "$rc" "$((t1 - t0))" "$piece" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])) if sys.argv[1] else {}
outs = s.get("metrics") or []
last = outs[-1] if outs else {}
last = last.get("metrics", last) if isinstance(last, dict) else {}
print(s.get("status"), s.get("message"))
print(f"| piece | card | exit | wall [s] | t reached [s] | steps | p-steps/s | max speed [m/s] | pool drift [m] |")
print(f"| {sys.argv[5]} | {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {s.get('simulated_time', '?'):.4g} | "
      f"{s.get('steps', '?')} ({s.get('steps_this_run', '?')} here) | {s.get('particle_steps_per_second', 0):.3e} | {last.get('max_speed', '?')} | "
      f"{last.get('pool_level_drift', '?')} |")
PY
