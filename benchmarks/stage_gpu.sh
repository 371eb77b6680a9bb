#!/usr/bin/env bash
# Stage warp-lang (+ extra wheels) for the device machine in TWO carries instead of three.
# Run from the project's root:   bash benchmarks/stage_gpu.sh [WARP_WHEEL_OR_VERSION] [EXTRA_WHEEL...]
# warp/bin/warp.so (285 MB) is what does not fit one 64 MiB carry: xz -9 takes it to ~78 MB, which goes as
# .gpu/a (first 60 MiB) and .gpu/b (the rest, with the wheel's other files as a .tar.xz, the extras and install.sh).
# Device calls, back to back:
#   carry [".gpu/a"]:  mkdir -p /tmp/wp && cp .gpu/a/* /tmp/wp/
#   carry [".gpu/b"]:  bash .gpu/b/install.sh >/dev/null && export PYTHONPATH=/tmp/site &&
#                      python3 -m pip install -q --no-deps --no-build-isolation -e . >/dev/null 2>&1; <command>
# (xz -9 of warp.so takes ~3 min on 2 cores here.)
set -euo pipefail
src=${1:-1.19.0}; shift || true
root=$(git rev-parse --show-toplevel); cd "$root"
grep -qx '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >> .git/info/exclude
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
if [ -f "$src" ]; then whl=$src; else
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
    --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 -d "$tmp" "warp-lang==$src"
  whl=$(ls "$tmp"/warp_lang-*.whl); fi
mkdir -p "$tmp/x" && (cd "$tmp/x" && python3 -m zipfile -e "$whl" .)
rm -rf .gpu/a .gpu/b && mkdir -p .gpu/a .gpu/b
xz -9 -T2 -c "$tmp/x/warp/bin/warp.so" > "$tmp/warp.so.xz"
(cd "$tmp" && split -b 60M warp.so.xz wso.part-)
mv "$tmp/wso.part-aa" .gpu/a/; mv "$tmp"/wso.part-a[b-z] .gpu/b/
(cd "$tmp/x" && tar -cJf "$root/.gpu/b/rest.tar.xz" --exclude=warp/bin/warp.so .)
for w in "$@"; do cp "$w" .gpu/b/; done
cat > .gpu/b/install.sh <<'EOF'
#!/usr/bin/env bash
# Call 2 of the two-call staging (call 1 copied .gpu/a/* to /tmp/wp): unpack warp into /tmp/site, install extras.
set -e
mkdir -p /tmp/wp /tmp/site && cp .gpu/b/* /tmp/wp/
cd /tmp/wp && tar -xJf rest.tar.xz -C /tmp/site && cat wso.part-* | xz -d > /tmp/site/warp/bin/warp.so && rm -f wso.part-*
if ls ./*.whl >/dev/null 2>&1; then python3 -m pip install -q --no-index --no-deps --target /tmp/site ./*.whl; fi
echo "installed into /tmp/site: $(ls /tmp/site | tr '\n' ' ')"
EOF
du -sh .gpu/a .gpu/b
