#!/usr/bin/env bash
# Reproduces docs/PERFORMANCE.md in one command: every criterion benchmark of the workspace, the
# wall time of the two whole scenarios through the CLI, and the firmware size; with --peers also the
# gym-electric-motor comparison (benches/peers/gem_vs_evtraction.sh, installs GEM into a throw-away
# venv). Prints one table of criterion medians at the end (from target/criterion/*/new/*.json).
#
#   scripts/perf.sh            # benches + scenarios + firmware size
#   scripts/perf.sh --peers    # … and the GEM ratio
#   scripts/perf.sh --quick    # shorter criterion runs (noisier)
set -euo pipefail
cd "$(dirname "$0")/.."

peers=0
quick=()
for a in "$@"; do
  case "$a" in
    --peers) peers=1 ;;
    --quick) quick=(-- --warm-up-time 0.2 --measurement-time 0.5) ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "unknown option: $a" >&2; exit 2 ;;
  esac
done

start=$(date +%s)
echo "== criterion benchmarks"
log=$(mktemp)
for p in evtraction-benches fastlibm nn observer vehicle; do
  echo "   cargo bench -p $p"
  if ! cargo bench -p "$p" --bench '*' "${quick[@]}" >"$log" 2>&1; then
    tail -n 40 "$log" >&2
    exit 1
  fi
done
rm -f "$log"

echo "== whole scenarios through the CLI (release build, outputs written; best of 3)"
cargo build --release -p sim-cli >/dev/null 2>&1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for scen in test1 test2; do
  best=""
  for _ in 1 2 3; do
    t0=$(date +%s%N)
    digest=$("${CARGO_TARGET_DIR:-target}"/release/sim-cli "$scen" --out "$out/$scen" | awk '/^trace_sha256/ { print $2 }')
    t1=$(date +%s%N)
    ms=$(( (t1 - t0) / 1000000 ))
    if [ -z "$best" ] || [ "$ms" -lt "$best" ]; then best=$ms; fi
  done
  printf '%-6s %6d ms   trace_sha256 %s\n' "$scen" "$best" "$digest"
done

echo "== firmware (thumbv7em-none-eabihf, f32)"
./scripts/fw-size.sh 2>&1 | grep -vE '^ *(Compiling|Finished|Updating|Locking|Downloaded|Downloading)'

if [ "$peers" = 1 ]; then
  echo "== gym-electric-motor 3.0.3 vs evtraction"
  benches/peers/gem_vs_evtraction.sh
fi

echo "== criterion medians"
START="$start" python3 - <<'EOF'
import json, os, pathlib
rows = []
start = int(os.environ["START"])
for est in sorted(pathlib.Path(os.environ.get("CARGO_TARGET_DIR", "target"), "criterion").glob("**/new/estimates.json")):
    if est.stat().st_mtime < start:
        continue  # a benchmark that this run did not measure
    bench = json.loads((est.parent / "benchmark.json").read_text())
    med = json.loads(est.read_text())["median"]
    ns = med["point_estimate"]
    lo, hi = med["confidence_interval"]["lower_bound"], med["confidence_interval"]["upper_bound"]
    rows.append((bench["full_id"], ns, lo, hi))
def fmt(ns):
    return f"{ns / 1e6:.2f} ms" if ns >= 1e6 else f"{ns / 1e3:.2f} µs" if ns >= 1e4 else f"{ns:.1f} ns"
w = max((len(r[0]) for r in rows), default=10)
for name, ns, lo, hi in rows:
    print(f"{name:<{w}}  {fmt(ns):>10}  ({fmt(lo)} – {fmt(hi)})")
EOF
