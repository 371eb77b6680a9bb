#!/usr/bin/env bash
# The single-phase step (dam_break_3d, bench_step.py) of two or more commits' trees, timed alternately on one warm card.
#   bash benchmarks/speed/ab_step.sh DIR_WITH_TARBALLS [sizes] [steps] [rounds]
# Each tarball is `git archive` of one commit (benchmarks/gpu/stage_gpu.sh makes them from AB_TREES), named
# COMMIT.tgz (timed with --paths optimised) or COMMIT@PATHS.tgz (PATHS: that tree's bench_step.py paths, comma
# separated, e.g. 804ff13@hashgrid_old.tgz for the kernels before the one neighbour loop).  Each tree is unpacked
# under /tmp/ab/<name>, installed (editable, re-pointed before each run) and timed with its own
# benchmarks/speed/bench_step.py; round r runs every tree once, so drifts of the card hit every tree alike.  At the end
# the editable install points at the tree this script was called from again.  Results: $OUT/ab_<name>_r<r>.json and a
# table of the minimum and median ms/step per tree, path and size.
set -uo pipefail
src=$1; sizes=${2:-1e6}; steps=${3:-20}; rounds=${4:-3}
out=${OUT:-gpu_out}; mkdir -p "$out"; export PYTHONUNBUFFERED=1
here=$(pwd)
install() { python3 -m pip install -q --no-deps --no-build-isolation -e "$1" >/dev/null 2>&1; }
names=()
for t in "$src"/*.tgz; do
  n=$(basename "$t" .tgz); names+=("$n"); rm -rf "/tmp/ab/$n"; mkdir -p "/tmp/ab/$n" && tar -xzf "$t" -C "/tmp/ab/$n"
done
[ ${#names[@]} -ge 2 ] || { echo "ab_step.sh: $src holds ${#names[@]} tarball(s); two or more are compared" >&2; exit 2; }
for r in $(seq 1 "$rounds"); do
  for n in "${names[@]}"; do
    paths=optimised; [[ "$n" == *@* ]] && paths=${n#*@}
    install "/tmp/ab/$n"
    (cd "/tmp/ab/$n" && python3 benchmarks/speed/bench_step.py --device "${DEVICE:-cuda}" --sizes "$sizes" \
      --steps "$steps" --paths "$paths" --json "$out/ab_${n//@/+}_r$r.json" 2>&1 | grep -v "^Module" | tail -3 \
      | sed "s/^/[$n r$r] /")
  done
done
install "$here"
python3 - "$out" <<'PY'
import collections, glob, json, sys
d = collections.defaultdict(list)
for f in sorted(glob.glob(sys.argv[1] + "/ab_*_r*.json")):
    tree = f.split("/ab_")[-1].rsplit("_r", 1)[0].split("+")[0]
    for row in json.load(open(f))["rows"]:
        d[(row["fluid"], tree, row.get("path", "?"))].append(row["ms_per_step"])
print(f"{'tree':>10} {'path':<14} {'fluid':>11}  ms/step: min  median  (all rounds)")
for (nf, tree, path), v in sorted(d.items()):
    v = sorted(v)
    print(f"{tree:>10} {path:<14} {nf:>11,d}  {v[0]:9.3f} {v[len(v) // 2]:8.3f}  {[round(x, 3) for x in v]}")
PY
