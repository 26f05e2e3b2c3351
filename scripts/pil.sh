#!/usr/bin/env bash
# Processor-in-the-loop check: a 0.05 s Test 1 (windows [0.02, 0.03) and [0.04, 0.05) s, load
# step at 0.035 s) with the controller on the firmware image under QEMU mps2-an386, for the
# paper configuration (dtnc + MRAS) and for dtc, and a 0.02 s Test 2-HS (flying start, encoder;
# windows inside it) with both inverters' master-slave pair drives on the target (the paper
# variant, sensorless, is the PIL test of tests/precision.rs); each compared with the host f32
# run (--set control.precision=f32): the trace digests must be equal. Prints the target's
# instruction counts and peak stack. Usage: scripts/pil.sh [--install] (--install: apt-get
# qemu-system-arm quietly if missing; scripts/test.sh installs it earlier). The image comes from
# scripts/fw-size.sh (run first). Prints "SKIPPED: ..." and exits 0 without the emulator.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v qemu-system-arm >/dev/null 2>&1 && [ "${1:-}" = --install ] \
   && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null 2>&1 || true
fi
if ! command -v qemu-system-arm >/dev/null 2>&1; then
  echo "SKIPPED: qemu-system-arm cannot be installed on this machine (no PIL check)"
  exit 0
fi

export EVTRACTION_FW_IMAGE="${EVTRACTION_FW_IMAGE:-${CARGO_TARGET_DIR:-$PWD/target/fw}/thumbv7em-none-eabihf/release/evtraction-fw}"
if [ ! -f "$EVTRACTION_FW_IMAGE" ]; then
  echo "FAIL: firmware image $EVTRACTION_FW_IMAGE missing (run scripts/fw-size.sh first)"
  exit 1
fi
cargo build -q -p sim-cli
BIN="${CARGO_TARGET_DIR:-$PWD/target}/debug/sim-cli"
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
SHORT=(--set scenario.t_end_s=0.05 --set "scenario.window_pre_s=[0.02,0.03]"
       --set "scenario.window_post_s=[0.04,0.05]" --set scenario.load_step_s=0.035)
# compare LABEL PIL_OUTPUT HOST_OUTPUT: prints the target's counters of the PIL run and whether
# its trace digest equals the host f32 run's (a difference or a missing digest sets fail=1).
compare() {
  local label=$1 pil=$2 host=$3 d_pil d_host
  d_pil=$(awk '/^trace_sha256/ { print $2 }' <<<"$pil")
  d_host=$(awk '/^trace_sha256/ { print $2 }' <<<"$host")
  grep '^target:' <<<"$pil" | sed "s/^/$label /"
  if [ -n "$d_pil" ] && [ "$d_pil" = "$d_host" ]; then
    echo "$label PIL digest $d_pil = host f32 digest: OK"
  else
    echo "$label PIL digest ${d_pil:-none} != host f32 digest ${d_host:-none}: FAIL"
    fail=1
  fi
}
fail=0
for c in dtnc dtc; do
  pil=$("$BIN" test1 --pil qemu --controller "$c" "${SHORT[@]}" --out "$OUT/pil-$c")
  host=$("$BIN" test1 --controller "$c" "${SHORT[@]}" --set control.precision=f32 --out "$OUT/host-$c")
  compare "$c" "$pil" "$host"
done
SHORT2=(--set scenario.t_end_s=0.02 --set "scenario.straight_window_s=[0.01,0.02]"
        --set "scenario.turn_windows_s=[[0.01,0.015],[0.015,0.02]]")
for c in hs:encoder; do
  v=${c%%:*}; src=${c##*:}
  pil=$("$BIN" test2 --pil qemu --variant "$v" --set "control.speed_source=$src" "${SHORT2[@]}" --out "$OUT/pil2-$v")
  host=$("$BIN" test2 --variant "$v" --set "control.speed_source=$src" "${SHORT2[@]}" \
         --set control.precision=f32 --out "$OUT/host2-$v")
  compare "test2 $v $src" "$pil" "$host"
done
exit "$fail"
