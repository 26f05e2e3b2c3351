#!/usr/bin/env bash
# Peer comparison (a benchmark, not a test; CI does not run it): the same 1 s / 20 µs problem —
# Table 1 IPMSM, V_dc = 400 V, a fixed open-loop switching sequence, 50 000 control periods — in
# gym-electric-motor 3.0.3 (`Finite-SC-PMSM-v0`, finite-control-set B6 bridge) and in evtraction's
# plant (`benches/plant_1s.rs`), both integration schemes; evtraction's full closed loop (plant +
# DTC + SMC per control period, `benches/closed_loop_1s.rs`) beside it; and each engine's open-loop
# current error against the exact solution (reference CSV case), so that ratios can be quoted at
# equal accuracy. Prints steps/s, errors and ratios, and the load average before and after.
#
# Creates a throwaway venv in a temp dir (PyPI must be reachable); nothing is installed elsewhere.
# Usage: benches/peers/gem_vs_evtraction.sh [--steps N]   (default 50000 = 1 s of simulated time)
set -euo pipefail
# numpy's OpenBLAS starts a worker per core that spins for about a second after import (measured:
# a 64-environment VectorEnv on one thread ran at 1.4 M env-steps/s beside it, 2.15 M without it,
# on this 2-core machine); neither engine calls BLAS in the loops timed here, so both sides run
# with one BLAS thread.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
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

echo "== evtraction examples (release)"
cargo build --release --quiet -p evtraction-benches --example plant_1s --example closed_loop_1s
BIN="${CARGO_TARGET_DIR:-target}/release/examples/plant_1s"
CL="${CARGO_TARGET_DIR:-target}/release/examples/closed_loop_1s"

echo "== load average before: $(cut -d' ' -f1-3 /proc/loadavg) on $(getconf _NPROCESSORS_ONLN) cores"
echo "== running (${STEPS} steps of 20 µs each)"
{
  # Open-loop error against the exact solution, both engines, at every step used below.
  for n in 1 2 4 6 8; do "$BIN" --openloop --substeps "$n"; done
  for n in 1 2; do "$BIN" --openloop --substeps "$n" --rk6; done
  "$work/venv/bin/python" benches/peers/gem_step.py --openloop
  # Plant level: both schemes (`reference`: every RK4 stage its own sin/cos; `fast`: one own-kernel
  # sin/cos per period, rotations by angle addition).
  "$BIN" --steps "$STEPS" --substeps 4
  "$BIN" --steps "$STEPS" --substeps 1
  for n in 1 2 4 6 8; do "$BIN" --steps "$STEPS" --substeps "$n" --fast; done
  # Butcher's sixth-order method (`integrator.method = "rk6"`), one and two steps per period.
  for n in 1 2; do "$BIN" --steps "$STEPS" --substeps "$n" --fast --rk6; done
  # The full closed loop per control period (plant + DTC + SMC + MTPA, encoder), trace recorded.
  "$CL" --scheme fast
  "$CL" --scheme reference
  "$CL" --scheme fast --trace-off
  "$CL" --scheme fast-rk6 --trace-off
  "$work/venv/bin/python" benches/peers/gem_step.py --steps "$STEPS"
} | tee "$work/results.jsonl"
echo "== load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

"$PY" - "$work/results.jsonl" <<'PYEOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
err = {}
for r in rows:
    if r.get("case") == "openloop":
        err[(r["engine"].split()[0], r["solver"])] = r["max_abs_error_a"]
def our_err(solver):
    # rk4x4-fast -> rk4x4; the closed loop runs at Test 1's 4 RK4 sub-steps, or one RK6 step
    base = solver.replace("-fast", "")
    if base.startswith("closed-loop"):
        base = "rk6x1" if base.endswith("rk6") else "rk4x4"
    return err.get(("evtraction", base))
timed = [r for r in rows if "steps_per_s" in r]
ours = [r for r in timed if r["engine"] == "evtraction"]
gem = [r for r in timed if r["engine"].startswith("gym-electric-motor")]
print()
print(f"{'engine':<26} {'solver':<26} {'level':<12} {'steps/s':>13} {'open-loop err [A]':>18}  final Ω [rad/s]")
for r in ours:
    lvl = "closed loop" if r["solver"].startswith("closed") else "plant"
    if r["solver"].startswith("closed") and not r.get("trace", True):
        lvl = "closed,notr"
    e = our_err(r["solver"])
    print(f"{'evtraction':<26} {r['solver']:<26} {lvl:<12} {r['steps_per_s']:>13,.0f} {e if e is not None else float('nan'):>18.2e}  {r['final_speed_mech']:.4f}")
for r in gem:
    e = err.get(("gym-electric-motor", r["solver"]))
    print(f"{r['engine']:<26} {r['solver']:<26} {r['level']:<12} {r['steps_per_s']:>13,.0f} {e:>18.2e}  {r['final_omega']:.4f}")
print()
print("ratios (evtraction steps/s / GEM steps/s):")
for g in gem:
    ge = err.get(("gym-electric-motor", g["solver"]))
    for o in ours:
        print(f"  {o['solver']:<26} / GEM {g['solver']:<6} {g['level']:<9}: {o['steps_per_s'] / g['steps_per_s']:>9,.0f}x")
    # The fastest plant setting of ours at equal or better open-loop accuracy.
    ok = [o for o in ours if not o["solver"].startswith("closed") and (our_err(o["solver"]) or 1.0) <= ge]
    if ok:
        best = max(ok, key=lambda o: o["steps_per_s"])
        print(f"  at equal accuracy (error {our_err(best['solver']):.2e} <= GEM {ge:.2e} A): {best['solver']} / GEM {g['solver']} {g['level']} = {best['steps_per_s'] / g['steps_per_s']:,.0f}x")
    print()
PYEOF
