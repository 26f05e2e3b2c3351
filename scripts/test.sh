#!/usr/bin/env bash
# The one test command: sets up what the tests need on a fresh machine and runs them all
# (Rust: fmt, clippy, no_std thumb build, tests; Python: wheel in a fresh venv + pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
step() { printf '\n== %s (%ss)\n' "$1" "$(( $(date +%s) - start ))"; }

step "toolchain"
cargo --version
rustup component add rustfmt clippy >/dev/null 2>&1 || true

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "no_std build for thumbv7em-none-eabihf"
NOSTD_CRATES=()
for c in fastlibm numerics pmsm dtc observer nn vehicle; do
  [ -d "crates/$c" ] && NOSTD_CRATES+=(-p "$c")
done
if rustup target list --installed 2>/dev/null | grep -q '^thumbv7em-none-eabihf$' \
   || rustup target add thumbv7em-none-eabihf >/dev/null 2>&1; then
  cargo build "${NOSTD_CRATES[@]}" --no-default-features --target thumbv7em-none-eabihf
else
  echo "SKIPPED: the thumbv7em-none-eabihf target cannot be installed on this machine"
fi

step "firmware size (thumbv7em-none-eabihf, f32)"
./scripts/fw-size.sh

step "qemu-system-arm (for the processor-in-the-loop tests)"
if ! command -v qemu-system-arm >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  apt-get update -qq >/dev/null 2>&1 || true
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null 2>&1 || true
fi
command -v qemu-system-arm >/dev/null 2>&1 && qemu-system-arm --version | head -1 \
  || echo "SKIPPED: qemu-system-arm cannot be installed on this machine (no PIL tests)"
export EVTRACTION_FW_IMAGE="${CARGO_TARGET_DIR:-$PWD/target/fw}/thumbv7em-none-eabihf/release/evtraction-fw"

step "cargo test (workspace, all targets; benches run once in test mode)"
# The fuzz targets run a short smoke here and in full (with their figures) in the next step.
EVTRACTION_FUZZ_CASES=200 cargo test --workspace --all-targets
cargo test --workspace --doc

step "fuzz: config + --set, weights document, sweep file (proptest, corpus replayed first)"
# --workspace (not -p sim-cli) keeps the workspace's feature set, so the test binary of the
# previous step is reused instead of rebuilt.
cargo test --workspace --test fuzz -- --nocapture 2>&1 | tee target/fuzz.log | grep -E '^fuzz |test result'
grep -q 'test result: ok' target/fuzz.log

step "processor-in-the-loop: firmware on QEMU mps2-an386 vs host f32 (0.05 s Test 1)"
./scripts/pil.sh

step "cross-platform sameness: digests x86_64 release = debug = aarch64 (qemu-aarch64), 1 = 2 sweep threads"
./scripts/cross.sh

if [ -f crates/py/pyproject.toml ]; then
  step "python: venv, wheel, pytest"
  python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -r crates/py/requirements-test.txt
  rm -rf target/wheels
  # The wheel that ships to cluster workers: abi3 (CPython 3.9+), manylinux2014 (glibc 2.17),
  # linked by zig (the `ziglang` package) so that a newer host glibc does not leak into it;
  # maturin refuses a wheel whose symbols are too recent for the tag.
  PATH="$PWD/.venv/bin:$PATH" .venv/bin/maturin build --release -m crates/py/Cargo.toml \
    --compatibility manylinux2014 --zig --out target/wheels
  ls target/wheels
  .venv/bin/python -m pip install --quiet --force-reinstall --no-deps target/wheels/evtraction_rs-*.whl
  .venv/bin/python -m pytest -q crates/py/tests

  step "python: walk-through (short horizons and training)"
  .venv/bin/python examples/walkthrough.py --quick --render target/walkthrough/WALKTHROUGH.md
fi

step "done"
