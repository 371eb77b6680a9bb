#!/usr/bin/env bash
# Stage warp-lang for the device machine (it has no internet and no warp-lang; h5py and numpy are in its image).
# Run from the project's root:   bash benchmarks/gpu/stage_gpu.sh [one|two] [WARP_WHEEL_OR_VERSION] [EXTRA_WHEEL... (two)]
# (PYTHON=...: an interpreter with this project installed, for the kernel-cache pass; default python3)
#
# one (default): ONE carry, .gpu/one (~62.6 MB; with the project tree under the 64 MiB a call takes):
#   warp/bin/warp.so (285 MB) as xz with the x86 BCJ filter (60.8 MB, against 78.0 MB for plain xz -9; ~6.5 min
#   on 2 cores here), the wheel's Python files without warp-clang.so, tests and examples (1.4 MB: so NO Warp CPU
#   backend there, only CUDA), and the kernel caches of benchmarks/gpu/precompile_cuda.py (sm_90 CUBIN, ~0.3 MB).
#     carry [".gpu/one"]:  bash .gpu/one/install.sh && export PYTHONPATH=/tmp/site WARP_CACHE_PATH=/tmp/kc &&
#                          python3 -m pip install -q --no-deps --no-build-isolation -e . >/dev/null 2>&1; <command>
# two: TWO carries with the whole wheel (CPU backend too):
#     carry [".gpu/a"]:    mkdir -p /tmp/wp && cp .gpu/a/* /tmp/wp/
#     carry [".gpu/b"]:    bash .gpu/b/install.sh >/dev/null && export PYTHONPATH=/tmp/site &&
#                          python3 -m pip install -q --no-deps --no-build-isolation -e . >/dev/null 2>&1; <command>
# The trees of AB_TREES for benchmarks/speed/ab_step.sh: .gpu/one/ab (one), .gpu/ab (two: a carry of its own).
set -euo pipefail
mode=${1:-one}; src=${2:-1.19.0}; shift $(( $# < 2 ? $# : 2 ))
case "$mode" in one|two) ;; *) echo "usage: bash benchmarks/gpu/stage_gpu.sh [one|two] [WARP_WHEEL_OR_VERSION]" >&2; exit 2;; esac
root=$(git rev-parse --show-toplevel); cd "$root"
# AB_TREES: the commits benchmarks/speed/ab_step.sh times against each other on the card, each COMMIT or
# COMMIT@PATHS (its bench_step.py paths).  Default: 804ff13@hashgrid_old (the kernels before the one neighbour loop,
# each pass with its own hash-grid query: that tree's Performance(legacy_passes=True)) and this HEAD with its CUDA
# default.  Each is `git archive` of the files a bench run needs, as <short hash>[@PATHS].tgz (~0.2 MB)
stage_ab_trees() {
  mkdir -p "$1"
  for t in ${AB_TREES-804ff13@hashgrid_old HEAD}; do
    c=${t%%@*}; tail=""; [[ "$t" == *@* ]] && tail="@${t#*@}"
    git archive --format=tar.gz -o "$1/$(git rev-parse --short "$c")$tail.tgz" "$c" -- pyproject.toml README.md \
      warp_sph kernels scenes render benchmarks/speed
  done
  ls "$1"
}
grep -qx '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >> .git/info/exclude
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
if [ -f "$src" ]; then whl=$src; else
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 -d "$tmp" "warp-lang==$src"
  whl=$(ls "$tmp"/warp_lang-*.whl); fi
mkdir -p "$tmp/x" && (cd "$tmp/x" && python3 -m zipfile -e "$whl" .)

if [ "$mode" = two ]; then
  rm -rf .gpu/a .gpu/b && mkdir -p .gpu/a .gpu/b
  xz -9 -T2 -c "$tmp/x/warp/bin/warp.so" > "$tmp/warp.so.xz"
  (cd "$tmp" && split -b 60M warp.so.xz wso.part-)
  mv "$tmp/wso.part-aa" .gpu/a/; mv "$tmp"/wso.part-a[b-z] .gpu/b/
  (cd "$tmp/x" && tar -cJf "$root/.gpu/b/rest.tar.xz" --exclude=warp/bin/warp.so .)
  for w in "$@"; do cp "$w" .gpu/b/; done  # extra wheels (h5py's, say; the image has h5py too)
  rm -rf .gpu/ab && stage_ab_trees .gpu/ab
  cat > .gpu/b/install.sh <<'EOF'
#!/usr/bin/env bash
# Call 2 of the two-call staging (call 1 copied .gpu/a/* to /tmp/wp): unpack warp into /tmp/site.
set -e
mkdir -p /tmp/wp /tmp/site && cp .gpu/b/* /tmp/wp/
cd /tmp/wp && tar -xJf rest.tar.xz -C /tmp/site && cat wso.part-* | xz -d > /tmp/site/warp/bin/warp.so && rm -f wso.part-*
if ls ./*.whl >/dev/null 2>&1; then python3 -m pip install -q --no-index --no-deps --target /tmp/site ./*.whl; fi
echo "installed into /tmp/site: $(ls /tmp/site | tr '\n' ' ')"
EOF
  du -sh .gpu/a .gpu/b; exit 0
fi

rm -rf .gpu/one && mkdir -p .gpu/one
stage_ab_trees .gpu/one/ab
xz --x86 --lzma2=preset=9e,dict=512MiB -T1 -c "$tmp/x/warp/bin/warp.so" > .gpu/one/wso.xz
(cd "$tmp/x" && tar -cf - --exclude=warp/bin/warp.so --exclude=warp/bin/warp-clang.so --exclude=warp/tests \
  --exclude=warp/examples --exclude='*.pyi' --exclude='warp/native/*.cpp' --exclude='warp/native/*.cu' . \
  | xz -9e > "$root/.gpu/one/rest.tar.xz")  # the native library's own sources and the stubs are not needed to run
# the runs' kernels, compiled here for sm_90 with the same Warp (the wheel's own warp-clang gives the CPU pass)
# STAGE_JOBS: which runs' kernels to precompile (default "tgv acc"; "dv" = the single-phase davinci_jet run with the
# CUDA defaults; "bench" = benchmarks/speed/bench_step.py's hashgrid and verlet paths; the AB_TREES other than this
# tree compile their kernels on the card)
declare -A JOBARGS=([tgv]="--tgv" [acc]="--accuracy full" [dv]="--davinci" [bench]="--bench-step hashgrid,verlet")
for name in ${STAGE_JOBS:-tgv acc}; do job="$name ${JOBARGS[$name]}"
  set -- $job; name=$1; shift
  WARP_CACHE_PATH="$tmp/kc_$name" PYTHONPATH="$tmp/x" "${PYTHON:-python3}" benchmarks/gpu/precompile_cuda.py --arch 90 "$@" \
    | { grep -v '^Warp\|^   \|^Module' || true; }
  (cd "$tmp/kc_$name" && find . -name '*.o' -delete -o -name '*.cpp' -delete -o -name '*.cu' -delete &&
   for d in */*/; do ls "$d" | grep -q '\.cubin$' || rm -rf "$d"; done && tar -cJf "$root/.gpu/one/kc_$name.tar.xz" .)
done
cat > .gpu/one/install.sh <<'EOF'
#!/usr/bin/env bash
# One-call staging: warp (CUDA only: no warp-clang.so) into /tmp/site, the sm_90 kernel caches into /tmp/kc.
set -e
mkdir -p /tmp/site /tmp/kc && tar -xJf .gpu/one/rest.tar.xz -C /tmp/site
xz -d -c .gpu/one/wso.xz > /tmp/site/warp/bin/warp.so
for k in .gpu/one/kc*.tar.xz; do tar -xJf "$k" -C /tmp/kc; done
echo "installed into /tmp/site: $(ls /tmp/site | tr '\n' ' '); kernel cache: $(ls /tmp/kc/* | wc -l) entries"
EOF
tree=$(git ls-files -z | xargs -0 du -cb 2>/dev/null | tail -1 | cut -f1); one=$(du -sb .gpu/one | cut -f1)
echo "one carry: $one B + tracked tree $tree B = $((one + tree)) B of 67108864"
[ $((one + tree)) -lt 67108864 ] || { echo "too big for one call" >&2; exit 1; }
