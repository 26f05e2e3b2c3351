#!/usr/bin/env bash
# Peer comparison (a benchmark, not a test; CI does not run it): the same 1 s / 20 µs problem —
# Table 1 IPMSM, V_dc = 400 V, a fixed open-loop switching sequence, 50 000 control periods — in
# gym-electric-motor 3.0.3 (`Finite-SC-PMSM-v0`, finite-control-set B6 bridge) and in evtraction's
# plant (`benches/plant_1s.rs`). Prints steps/s of both and their ratio.
#
# Creates a throwaway venv in a temp dir (PyPI must be reachable); nothing is installed elsewhere.
# Usage: benches/peers/gem_vs_evtraction.sh [--steps N]   (default 50000 = 1 s of simulated time)
set -euo pipefail
cd "$(dirname "$0")/../.."
STEPS=50000
if [ "${1:-}" = "--steps" ]; then STEPS=$2; fi
PY=${PYTHON:-python3}

work=$(mktemp -d "${TMPDIR:-/tmp}/gem-peer.XXXXXX")
trap 'rm -rf "$work"' EXIT

echo "== venv + gym-electric-motor 3.0.3 in $work"
"$PY" -m venv "$work/venv"
# The versions this was measured with (gym-electric-motor 3.0.3 itself only asks for
# gymnasium>=0.29.1, numpy>=1.16.4, scipy>=1.4.1, matplotlib>=3.1.2).
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  gym-electric-motor==3.0.3 gymnasium==1.4.0 numpy==2.4.6 scipy==1.17.1 matplotlib==3.11.2
"$work/venv/bin/python" -m pip list --disable-pip-version-check 2>/dev/null \
  | grep -iE '^(gym-electric-motor|gymnasium|numpy|scipy) ' | tr -s ' ' | sed 's/^/   /'

echo "== evtraction plant example (release)"
cargo build --release --quiet -p evtraction-benches --example plant_1s
BIN="${CARGO_TARGET_DIR:-target}/release/examples/plant_1s"

echo "== running (${STEPS} steps of 20 µs each)"
{
  "$BIN" --steps "$STEPS" --substeps 4
  "$BIN" --steps "$STEPS" --substeps 4 --fast
  # h = 10 µs: open-loop error 6.7e-10 A on the reference CSV case, below GEM's 8.2e-10 A.
  "$BIN" --steps "$STEPS" --substeps 2 --fast
  "$BIN" --steps "$STEPS" --substeps 1
  "$BIN" --steps "$STEPS" --substeps 1 --fast
  "$work/venv/bin/python" benches/peers/gem_step.py --steps "$STEPS"
} | tee "$work/results.jsonl"

"$PY" - "$work/results.jsonl" <<'PYEOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
ours = [r for r in rows if r["engine"] == "evtraction"]
gem = [r for r in rows if r["engine"].startswith("gym-electric-motor")]
print()
print(f"{'engine':<28} {'solver':<11} {'level':<10} {'steps/s':>14} {'wall [s]':>10}  final Ω [rad/s]")
for r in ours:
    print(f"{'evtraction':<28} {r['solver']:<11} {'plant':<10} {r['steps_per_s']:>14,.0f} {r['seconds']:>10.4f}  {r['final_speed_mech']:.4f}")
for r in gem:
    print(f"{r['engine']:<28} {r['solver']:<11} {r['level']:<10} {r['steps_per_s']:>14,.0f} {r['seconds']:>10.4f}  {r['final_omega']:.4f}")
print()
for o in ours:
    for g in gem:
        print(f"ratio evtraction {o['solver']} / GEM {g['solver']} {g['level']}: {o['steps_per_s'] / g['steps_per_s']:,.0f}x")
PYEOF
