"""gym-electric-motor side of the peer comparison (run by gem_vs_evtraction.sh).

Builds GEM's finite-control-set PMSM speed-control environment `Finite-SC-PMSM-v0` with the
Table 1 motor of evtraction (R_s = 0.45 ohm, L_d = 0.54 mH, L_q = 1.05 mH, psi_f = 0.148 Wb,
p = 3, i_n = 94 A peak, J = 0.02 kg m^2 (rotor 0.01 + load 0.01), viscous friction 0.005 N m s, V_dc = 400 V) and
tau = 20 us, then applies the same fixed switching sequence as benches/plant_1s.rs for 1 s of
simulated time (50 000 steps) and times it. GEM's action index a = 4 S_a + 2 S_b + S_c is the
same packing as evtraction's `SwitchState`. Constraints are switched off so the episode never
terminates, and the dashboard callback is dropped (nothing is plotted).

Two timings per solver: `env.step(a)` (the Gymnasium API an RL agent pays for) and
`env.physical_system.simulate(a)` (plant + converter only, the like-for-like figure).
Prints one JSON line per measurement.
"""

import argparse
import json
import sys
import time
import warnings

import numpy as np

import gym_electric_motor as gem
from gym_electric_motor.physical_systems import solvers
from gym_electric_motor.physical_systems.mechanical_loads import PolynomialStaticLoad

TS = 20e-6
STEPS = 50_000
V_DC = 400.0
ACTIVE = [0b100, 0b110, 0b010, 0b011, 0b001, 0b101]  # V1..V6 as S_a S_b S_c bits


def action(k: int) -> int:
    """Every 4th period an active vector (V1..V6 advancing every 40 periods), V0 otherwise."""
    return ACTIVE[(k // 40) % 6] if k % 4 == 0 else 0


def make_env(solver: str):
    ode = {"euler": solvers.EulerSolver(), "scipy": solvers.ScipyOdeSolver()}[solver]
    env = gem.make(
        "Finite-SC-PMSM-v0",
        tau=TS,
        supply=dict(u_nominal=V_DC),
        motor=dict(
            motor_parameter=dict(p=3, r_s=0.45, l_d=0.54e-3, l_q=1.05e-3, psi_p=0.148, j_rotor=0.01),
            nominal_values=dict(i=94.0, u=V_DC, omega=1000.0, torque=65.55, epsilon=np.pi),
            limit_values=dict(i=10_000.0, u=V_DC, omega=100_000.0, torque=10_000.0, epsilon=np.pi),
        ),
        load=PolynomialStaticLoad(load_parameter=dict(a=0.0, b=0.005, c=0.0, j_load=0.01)),
        ode_solver=ode,
        constraints=(),
    )
    core = env.unwrapped
    dashboards = set(map(id, core._visualizations))
    core._callbacks = [c for c in core._callbacks if id(c) not in dashboards]
    core._visualizations = []
    return env


def run(solver: str, level: str, steps: int) -> dict:
    env = make_env(solver)
    env.reset(seed=0)
    core = env.unwrapped
    ps = core.physical_system
    t0 = time.perf_counter()
    if level == "env.step":
        for k in range(steps):
            env.step(action(k))
        last = core.current_state
    else:
        last = None
        for k in range(steps):
            last = ps.simulate(action(k))
    dt = time.perf_counter() - t0
    out = {
        "engine": "gym-electric-motor " + getattr(gem, "__version__", "3.0.3"),
        "solver": solver,
        "level": level,
        "steps": steps,
        "seconds": round(dt, 6),
        "steps_per_s": round(steps / dt, 1),
    }
    names = list(ps.state_names)
    for n in ("omega", "i_sd", "i_sq"):
        j = names.index(n)
        out[f"final_{n}"] = round(float(last[j] * ps.limits[j]), 6)  # states are normalised
    return out


def open_loop_error(solver: str) -> dict:
    """GEM's open-loop error against the exact solution: its PMSM electrical ODE (the one its
    physical system integrates) on the reference case of evtraction's plant_1s --openloop
    (Omega = 200 rad/s held, u_dq = (-20, 80) V from zero current, 5 ms), stepped at tau = 20 us with
    the chosen GEM solver exactly as `physical_system.simulate` calls it (set_f_params, then
    integrate to the next period end); worst |delta i| [A] at the 250 period ends against
    i(t) = i_ss + expm(M t)(i_0 - i_ss)."""
    from scipy.linalg import expm
    from gym_electric_motor.physical_systems.electric_motors import PermanentMagnetSynchronousMotor

    mp = dict(p=3, r_s=0.45, l_d=0.54e-3, l_q=1.05e-3, psi_p=0.148, j_rotor=0.01)
    motor = PermanentMagnetSynchronousMotor(motor_parameter=mp)
    omega, u = 200.0, np.array([-20.0, 80.0])
    ode = {"euler": solvers.EulerSolver(), "scipy": solvers.ScipyOdeSolver()}[solver]
    ode.set_system_equation(lambda t, y, u_dq: motor.electrical_ode(y, u_dq, omega))
    ode.set_initial_value(np.zeros(3), 0.0)
    w = mp["p"] * omega
    m = np.array([[-mp["r_s"] / mp["l_d"], w * mp["l_q"] / mp["l_d"]], [-w * mp["l_d"] / mp["l_q"], -mp["r_s"] / mp["l_q"]]])
    c = np.array([u[0] / mp["l_d"], (u[1] - w * mp["psi_p"]) / mp["l_q"]])
    iss = np.linalg.solve(m, -c)
    worst = 0.0
    for k in range(250):
        ode.set_f_params(u)
        y = ode.integrate((k + 1) * TS)
        exact = iss + expm(m * (k + 1) * TS) @ (-iss)
        worst = max(worst, abs(y[0] - exact[0]), abs(y[1] - exact[1]))
    return {
        "engine": "gym-electric-motor " + getattr(gem, "__version__", "3.0.3"),
        "case": "openloop",
        "solver": solver,
        "max_abs_error_a": worst,
    }


def main() -> int:
    warnings.filterwarnings("ignore")  # gymnasium's passive checker: obs outside the (normalised) space
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--solvers", default="euler,scipy")
    ap.add_argument("--levels", default="env.step,simulate")
    ap.add_argument("--openloop", action="store_true", help="print the open-loop errors only")
    a = ap.parse_args()
    if a.openloop:
        for solver in a.solvers.split(","):
            print(json.dumps(open_loop_error(solver)), flush=True)
        return 0
    for solver in a.solvers.split(","):
        for level in a.levels.split(","):
            print(json.dumps(run(solver, level, a.steps)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
