#!/usr/bin/env bash
# Cross-platform sameness, shown (spec motor-control Decision "Deterministic everywhere"):
# a short Test 1 and a short Test 2 in both integration schemes must give the same trace digests
#   * on x86_64, release build;
#   * on x86_64, debug build;
#   * on aarch64-unknown-linux-gnu (cross-built with Debian's gcc-aarch64-linux-gnu as linker, lean
#     `cross` profile), run under qemu-aarch64 user-mode emulation (Debian's qemu-user; the dynamic
#     loader and libc from libc6-arm64-cross through QEMU_LD_PREFIX);
# and a small sweep must give the same digests on 1 and 2 threads.
# Where the aarch64 packages or target cannot be had, the aarch64 part prints one `SKIPPED:` line.
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$(date +%s)
TARGET=aarch64-unknown-linux-gnu
TDIR="${CARGO_TARGET_DIR:-$PWD/target}"
OUT="$TDIR/cross-runs"
rm -rf "$OUT" && mkdir -p "$OUT"

# Short runs: Test 1 for 0.05 s (metric windows inside it) and Test 2 for 0.05 s.
RUNS=(
  "test1 --set scenario.t_end_s=0.05 --set scenario.window_pre_s=[0.02,0.03] --set scenario.window_post_s=[0.04,0.05]"
  "test2 --set scenario.t_end_s=0.05"
)
SCHEMES=(fast reference)

# digests BIN [WRAPPER...]: prints "scenario scheme digest" for every run.
digests() {
  local bin=$1 tag=$2
  shift 2
  local i=0
  for r in "${RUNS[@]}"; do
    for s in "${SCHEMES[@]}"; do
      i=$((i + 1))
      # shellcheck disable=SC2086
      d=$("$@" "$bin" $r --set integrator.scheme="$s" --out "$OUT/$tag-$i" | sed -n 's/^trace_sha256 //p')
      [ -n "$d" ] || { echo "no trace_sha256 from: $bin $r (scheme $s)" >&2; return 1; }
      echo "${r%% *} $s $d"
    done
  done
}

status=0
compare() {
  if [ "$2" = "$3" ]; then
    echo "same digests: $1"
  else
    echo "DIGESTS DIFFER: $1"
    diff <(echo "$2") <(echo "$3") || true
    status=1
  fi
}

echo "-- x86_64 release and debug builds of sim-cli"
cargo build -q --release -p sim-cli
cargo build -q -p sim-cli
host=$(digests "$TDIR/release/sim-cli" x86r)
echo "$host"
compare "x86_64 release vs x86_64 debug" "$host" "$(digests "$TDIR/debug/sim-cli" x86d)"

echo "-- sweep: 1 vs 2 threads"
cat >"$OUT/sweep.toml" <<'EOF'
scenario = "test1"
[base.scenario]
t_end_s = 0.03
window_pre_s = [0.01, 0.02]
window_post_s = [0.02, 0.03]
[grid]
"control.controller" = ["dtc", "dtnc"]
"integrator.scheme" = ["fast", "reference"]
EOF
"$TDIR/release/sim-cli" sweep --config "$OUT/sweep.toml" --threads 1 --out "$OUT/sweep1" >/dev/null 2>&1
"$TDIR/release/sim-cli" sweep --config "$OUT/sweep.toml" --threads 2 --out "$OUT/sweep2" >/dev/null 2>&1
sweep_digests() { grep -o '"trace_sha256": *"[0-9a-f]*"' "$1/sweep.json" | sort -u; }
s1=$(sweep_digests "$OUT/sweep1")
[ "$(echo "$s1" | wc -l)" = 4 ] || { echo "sweep: expected 4 distinct digests, got: $s1"; status=1; }
compare "sweep on 1 vs 2 threads" "$s1" "$(sweep_digests "$OUT/sweep2")"

echo "-- aarch64 under qemu-aarch64"
have_tools() {
  command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 && command -v qemu-aarch64 >/dev/null 2>&1 \
    && [ -d /usr/aarch64-linux-gnu/lib ]
}
if ! have_tools && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  apt-get update -qq >/dev/null 2>&1 || true
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc-aarch64-linux-gnu libc6-arm64-cross qemu-user \
    >/dev/null 2>&1 || true
fi
have_target() {
  rustup target list --installed 2>/dev/null | grep -q "^$TARGET\$" || rustup target add "$TARGET" >/dev/null 2>&1
}
if ! have_tools; then
  echo "SKIPPED: aarch64 digest check (gcc-aarch64-linux-gnu, libc6-arm64-cross or qemu-user cannot be installed)"
elif ! have_target; then
  echo "SKIPPED: aarch64 digest check (rustup target $TARGET cannot be installed)"
else
  CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc \
    cargo build -q --profile cross --target "$TARGET" -p sim-cli
  file "$TDIR/$TARGET/cross/sim-cli" 2>/dev/null | cut -d, -f1-2 || true
  export QEMU_LD_PREFIX=/usr/aarch64-linux-gnu
  arm=$(digests "$TDIR/$TARGET/cross/sim-cli" arm qemu-aarch64)
  compare "x86_64 vs aarch64 (qemu-aarch64)" "$host" "$arm"
fi
echo "cross-platform checks: $(( $(date +%s) - t0 )) s"
exit $status
