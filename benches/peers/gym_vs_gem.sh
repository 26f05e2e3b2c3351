#!/usr/bin/env bash
# gymnasium peer comparison (a benchmark, not a test; CI does not run it), side by side in one run:
# gym-electric-motor 3.0.3 `Finite-SC-PMSM-v0` `env.step` (its default scipy solver; Table 1 motor,
# τ = 20 µs, the fixed switching sequence of gem_step.py) against evtraction_rs's
# `evtraction/IPMSM-DTC-v0` through `gymnasium.make` and `evtraction_rs.envs.VectorEnv` (64 envs),
# plus snapshot()+restore() from Python. Prints steps/s and the ratios.
#
# GEM goes into a throwaway venv (PyPI must be reachable); evtraction_rs is taken from
# ${EVT_PYTHON:-.venv/bin/python} (build it first: maturin develop --release -m crates/py/Cargo.toml).
# Usage: benches/peers/gym_vs_gem.sh [--steps N]   (default 20000 GEM steps, 50000 ours)
set -euo pipefail
# numpy's OpenBLAS starts a worker per core that spins for about a second after import (measured:
# a 64-environment VectorEnv on one thread ran at 1.4 M env-steps/s beside it, 2.15 M without it,
# on this 2-core machine); neither engine calls BLAS in the loops timed here, so both sides run
# with one BLAS thread.
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
cd "$(dirname "$0")/../.."
GEM_STEPS=20000
if [ "${1:-}" = "--steps" ]; then GEM_STEPS=$2; fi
PY=${PYTHON:-python3}
EVT=${EVT_PYTHON:-.venv/bin/python}

work=$(mktemp -d "${TMPDIR:-/tmp}/gym-peer.XXXXXX")
trap 'rm -rf "$work"' EXIT
echo "== venv + gym-electric-motor 3.0.3 in $work"
"$PY" -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  gym-electric-motor==3.0.3 gymnasium==1.4.0 numpy==2.4.6 scipy==1.17.1 matplotlib==3.11.2

echo "== running"
echo "load before: $(uptime)"
{
  "$work/venv/bin/python" benches/peers/gem_step.py --steps "$GEM_STEPS" --solvers scipy --levels env.step
  "$EVT" benches/peers/gym_step.py
  "$work/venv/bin/python" benches/peers/gem_step.py --steps "$GEM_STEPS" --solvers scipy --levels env.step
} | tee "$work/results.jsonl"
echo "load after: $(uptime)"

"$PY" - "$work/results.jsonl" <<'PYEOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
gem = [r for r in rows if r["engine"].startswith("gym-electric-motor")]
ours = [r for r in rows if r["engine"].startswith("evtraction_rs") and "steps_per_s" in r]
g = sum(r["steps_per_s"] for r in gem) / len(gem)
print()
print(f"GEM Finite-SC-PMSM-v0 env.step (scipy, mean of {len(gem)} runs before/after ours): {g:,.0f} steps/s")
for r in ours:
    split = ""
    if "native_s" in r:
        split = (f"   per call {r['per_call_us']:.1f} µs, of which outside the native loop "
                 f"{r['per_call_outside_native_us']:.1f} µs")
    print(f"{r['level']:<62} {r['steps_per_s']:>12,.0f} steps/s {r['steps_per_s'] / g:>8,.1f}x GEM{split}")
for r in rows:
    if "us_per_pair" in r:
        print(f"{r['level']:<40} {r['us_per_pair']:.3f} µs")
PYEOF
