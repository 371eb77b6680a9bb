#!/usr/bin/env bash
# The single-phase step of two commits' trees, timed alternately on one warm card.
#   bash benchmarks/speed/ab_step.sh DIR_WITH_TARBALLS [sizes] [steps] [rounds]
# Each tarball (git archive of a commit, e.g. .gpu/7/416330c.tgz) is unpacked under /tmp/ab/<name>, installed
# (editable, re-pointed before each run) and timed with its own benchmarks/speed/bench_step.py --paths optimised.
set -uo pipefail
src=$1; sizes=${2:-1e6}; steps=${3:-20}; rounds=${4:-3}
out=${OUT:-gpu_out}; mkdir -p "$out"; export PYTHONUNBUFFERED=1
names=()
for t in "$src"/*.tgz; do
  n=$(basename "$t" .tgz); names+=("$n"); mkdir -p /tmp/ab/$n && tar -xzf "$t" -C /tmp/ab/$n
done
for r in $(seq 1 "$rounds"); do
  for n in "${names[@]}"; do
    python3 -m pip install -q --no-deps --no-build-isolation -e /tmp/ab/$n >/dev/null 2>&1
    (cd /tmp/ab/$n && python3 benchmarks/speed/bench_step.py --device cuda --sizes "$sizes" --steps "$steps" \
      --paths optimised --json "$out/ab_${n}_r$r.json" 2>&1 | grep -v "^Module" | tail -3 | sed "s/^/[$n r$r] /")
  done
done
python3 - "$out" <<'PY'
import glob, json, sys, collections
d = collections.defaultdict(list)
for f in sorted(glob.glob(sys.argv[1] + "/ab_*_r*.json")):
    name = f.split("/ab_")[1].rsplit("_r", 1)[0]
    for row in json.load(open(f))["rows"]:
        d[(row["fluid"], name)].append(row["ms_per_step"])
for (nf, name), v in sorted(d.items()):
    print(f"{name:>10} {nf:>10,d} fluid  ms/step min {min(v):8.3f}  median {sorted(v)[len(v) // 2]:8.3f}  all", [round(x, 3) for x in v])
PY
