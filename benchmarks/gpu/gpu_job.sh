#!/usr/bin/env bash
# Device-machine jobs (results under $OUT, or ./gpu_out):
#   bash benchmarks/gpu/gpu_job.sh bench [sizes] [steps]   step benchmark, reference and optimised paths, + CUDA unit tests
#   bash benchmarks/gpu/gpu_job.sh validate [cases...]     full validation cases (benchmarks/accuracy/validate_all.py)
#   bash benchmarks/gpu/gpu_job.sh pytest                  the whole test suite with --runslow on cuda
#   bash benchmarks/gpu/gpu_job.sh tgv [n1] [n2] [t_end]   3D Taylor-Green Re 1600, LES on and off
#   bash benchmarks/gpu/gpu_job.sh accuracy [args]         benchmarks/accuracy/accuracy.py full ladders on cuda (--case C adds to ${ACCDIR:-/tmp/acc})
#   bash benchmarks/gpu/gpu_job.sh post [res]              post-processing vs 20 solver steps
#   bash benchmarks/gpu/gpu_job.sh render                  1080p frame, >= 1M triangles + 1M particles
#   bash benchmarks/gpu/gpu_job.sh davinci [res] [phases] [steps]   davinci_jet step time and projection
#   bash benchmarks/gpu/gpu_job.sh dvrun res phases t_end [KEY=VALUE...]   davinci_jet run in ${DVDIR:-/tmp}/dv_res_phases,
#        continued from its last snapshot when that folder exists (the machine stays warm between calls); the
#        summary, the log and the renders of the last snapshot come back under $OUT; DVTIMEOUT=S interrupts the
#        run (SIGINT: summary written, snapshots kept) after S seconds
set -uo pipefail
what=${1:-bench}; shift || true
out=${OUT:-gpu_out}; mkdir -p "$out"
export PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader | tee "$out/card.txt"
case "$what" in
  bench)
    sizes=${1:-1e5,1e6,8e6}; steps=${2:-10}
    WARP_SPH_TEST_DEVICE=cuda timeout 150 python3 -m pytest -q -p no:cacheprovider tests/unit/test_performance.py \
      2>&1 | tail -5 | tee "$out/pytest_perf_cuda.log"
    python3 benchmarks/speed/bench_step.py --device cuda --sizes "$sizes" --steps "$steps" --json "$out/bench_step.json" \
      2>&1 | grep -v "^Module" | tee "$out/bench_step.log" ;;
  validate)
    python3 benchmarks/accuracy/validate_all.py --device cuda --json "$out/validate.json" "$@" 2>&1 | grep -v "^Module" \
      | tee "$out/validate.log" ;;
  post)
    python3 benchmarks/speed/bench_post.py --device cuda --resolution ${1:-196} --steps 20 --json "$out/bench_post.json" \
      2>&1 | grep -v "^Module" | tail -30 ;;
  render)
    python3 benchmarks/speed/bench_render.py --device cuda --json "$out/bench_render.json" --png "$out/bench_render.png" \
      2>&1 | grep -v "^Module" | tail -30 ;;
  davinci)
    python3 benchmarks/speed/bench_davinci.py --device cuda --resolution ${1:-20} --phases ${2:-1} --steps ${3:-100} \
      --json "$out/bench_davinci_${1:-20}_${2:-1}.json" 2>&1 | grep -v "^Module" | tail -60 ;;
  dvrun)
    res=$1; ph=$2; te=$3; shift 3; d=${DVDIR:-/tmp}/dv_${res}_${ph}; sets=(); for kv in "$@"; do sets+=(--set "$kv"); done
    last=$(ls $d/snapshot_*.h5 2>/dev/null | tail -1); from=(--set phases=$ph "${sets[@]}")
    if [ -n "$last" ]; then
      cp $d/summary.json "$out/summary_before_$(basename $last .h5).json"; from=(--restart $last)
    fi
    timeout -s INT ${DVTIMEOUT:-86400} python3 -m warp_sph.cli run davinci_jet --resolution $res --t-end $te --out $d \
      --device ${DEV:-cuda} --output-every 0.25 "${from[@]}" 2>&1 | grep -v "^Module" | tail -25
    cp $d/summary.json "$out/summary_dv_${res}_${ph}.json"
    python3 benchmarks/studies/snapshot_stats.py $d --top 3 > "$out/snapshot_stats_dv_${res}_${ph}.txt" 2>&1
    tail -24 "$out/snapshot_stats_dv_${res}_${ph}.txt"
    python3 -m warp_sph.cli render $d --source hdf5 --view all --frames last --device ${DEV:-cuda} --out "$out/render" \
      2>&1 | grep -v "^Module" | tail -8 ;;
  tgv)
    # the 3D Taylor-Green vortex on the GPU; partial results are saved every 10 outputs, so a cut-short call keeps its history
    python3 benchmarks/accuracy/tgv3d.py --device cuda --resolution ${1:-64} --resolution ${2:-128} --les both \
      --t-end ${3:-12} --out "$out" 2>&1 | grep -v "^Module" | tail -12 ;;
  accuracy)
    # the full speed-accuracy ladders on the GPU, in ${ACCDIR:-/tmp/acc} so that calls of some cases each
    # (--case ...) on a warm machine add to one results file; charts and JSON copied to $out/accuracy
    acc=${ACCDIR:-/tmp/acc}; mkdir -p "$acc"
    python3 benchmarks/accuracy/accuracy.py --device cuda --warm-jobs ${WARM_JOBS:-10} --out "$acc" "$@" 2>&1 | grep -v "^Module" | tail -40
    mkdir -p "$out/accuracy"; cp "$acc"/accuracy_* "$out/accuracy/" ;;
  pytest)
    WARP_SPH_TEST_DEVICE=cuda python3 -m pytest tests -q -ra --runslow -p no:cacheprovider 2>&1 \
      | tee "$out/pytest_cuda.log" | tail -40 ;;
esac
