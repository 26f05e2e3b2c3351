//! 1 s of the Table 1 IPMSM plant at T_s = 20 µs (50 000 control periods) under a fixed,
//! open-loop switching sequence, timed: the evtraction side of the peer comparison
//! `benches/peers/gem_vs_evtraction.sh` (the same problem is stepped in gym-electric-motor).
//!
//! Each period applies S(k) = [`action`]`(k)` at V_dc = 400 V and integrates the flux-state dq
//! model plus shaft (spec motor-control §1) with `--substeps` RK4 sub-steps (default 4, as the
//! simulator does). Prints one JSON line: steps, best wall time of `--repeats` runs, steps/s and
//! the final state (so the work cannot be optimised away and both sides can be sanity-checked).
//!
//! `--openloop` prints instead the open-loop current error against the exact solution at the
//! same step (so the ratios can be quoted at equal accuracy; see [`open_loop_error`]).
//!
//! `--fast` steps it as the `fast` integration scheme does (one sin/cos per period, rotations by
//! angle addition); without it, as `reference` (every RK4 stage its own sin/cos). `--rk6` (with
//! `--fast`, and with `--openloop`) takes Butcher's sixth-order method for the sub-steps instead
//! of RK4 (`integrator.method = "rk6"`).
//!
//! `cargo run --release -p evtraction-benches --example plant_1s -- [--steps N] [--substeps N] [--repeats N] [--fast [--rk6]] [--openloop [--rk6]]`
#![allow(missing_docs)]

use pmsm::{AlphaBeta, Machine, MachineState, MechParams, MotorParams, RkMethod, SwitchState, rk4_step};
use std::hint::black_box;
use std::time::Instant;

/// Control period T_s [s].
const TS: f64 = 20e-6;
/// Periods in 1 s (the default of `--steps`).
const STEPS: u32 = 50_000;
/// DC-link voltage [V].
const V_DC: f64 = 400.0;

/// The fixed switching sequence shared with the Python side: every 4th period an active vector
/// (V1…V6 advancing every 40 periods, i.e. a 208 Hz rotating field), V0 otherwise.
pub fn action(k: u64) -> SwitchState {
    if k.is_multiple_of(4) { SwitchState::ACTIVE[((k / 40) % 6) as usize] } else { SwitchState::V0 }
}

fn run(m: &Machine, steps: u32, substeps: u32) -> MachineState {
    let h = TS / f64::from(substeps);
    let mut x = m.initial_state(0.0, 0.0);
    for k in 0..u64::from(steps) {
        let v: AlphaBeta<f64> = action(k).voltage(V_DC);
        for j in 0..substeps {
            let t0 = k as f64 * TS + f64::from(j) * h;
            x = rk4_step(&x, t0, h, |_, s| m.derivative(s, v, 0.0));
        }
    }
    x
}

/// [`run`] as the `fast` integration scheme steps the plant: one sin/cos of θ_e per period, every
/// RK4 stage's voltage rotated by angle addition (`Machine::substep_rotating`).
fn run_fast(m: &Machine, steps: u32, substeps: u32, method: RkMethod) -> MachineState {
    let h = TS / f64::from(substeps);
    let mut x = m.initial_state(0.0, 0.0);
    for k in 0..u64::from(steps) {
        let v: AlphaBeta<f64> = action(k).voltage(V_DC);
        let (_, sc) = m.outputs_and_angle(&x);
        let v0 = m.period_voltage(v, sc);
        let mut l = MachineState { theta_mech: 0.0, ..x };
        for _ in 0..substeps {
            l = m.substep_rotating_with(&l, v0, 0.0, h, method);
        }
        x = MachineState { theta_mech: x.theta_mech + l.theta_mech, ..l };
    }
    x
}

fn arg(name: &str, default: u32) -> u32 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().unwrap_or_else(|_| panic!("{name} takes a positive integer")))
        .unwrap_or(default)
}

/// The open-loop error of this engine at `substeps` RK4 sub-steps per 20 µs: the reference CSV
/// case (`../shared/reference/pmsm_dq_step.csv`: Table 1 motor, Ω = 200 rad/s held, v_dq =
/// (−20, 80) V from zero current, 5 ms) integrated with h = 20 µs / `substeps`, worst |Δi| [A]
/// against the exact solution (`evtraction_tests::exact_dq_current`) at every 20 µs period end.
/// The voltage is constant in the rotor frame, so both schemes integrate the same thing here.
fn open_loop_error(substeps: u32, method: RkMethod) -> f64 {
    let motor = MotorParams::default();
    let m = Machine::new(motor, MechParams::default()).expect("Table 1 parameters are valid");
    let (w_e, v) = (motor.p() * 200.0, pmsm::Dq::new(-20.0, 80.0));
    let h = TS / f64::from(substeps);
    let mut psi = pmsm::Dq::new(motor.flux_pm_wb, 0.0);
    let mut worst: f64 = 0.0;
    for k in 0..250u32 {
        for j in 0..substeps {
            let t0 = f64::from(k) * TS + f64::from(j) * h;
            psi = method.step(&psi, t0, h, |_, p| m.flux_derivative(*p, v, w_e));
        }
        let i = m.current_dq(psi);
        let (d, q) = evtraction_tests::exact_dq_current(&motor, w_e, v.d, v.q, f64::from(k + 1) * TS);
        worst = worst.max((i.d - d).abs()).max((i.q - q).abs());
    }
    worst
}

fn main() {
    let steps = arg("--steps", STEPS).max(1);
    let substeps = arg("--substeps", 4).max(1);
    let rk6 = std::env::args().any(|a| a == "--rk6");
    let (method, name) = if rk6 { (RkMethod::Rk6, "rk6") } else { (RkMethod::Rk4, "rk4") };
    if std::env::args().any(|a| a == "--openloop") {
        println!(
            "{{\"engine\":\"evtraction\",\"case\":\"openloop\",\"solver\":\"{name}x{substeps}\",\"max_abs_error_a\":{:e}}}",
            open_loop_error(substeps, method)
        );
        return;
    }
    let repeats = arg("--repeats", 5).max(1);
    let fast = std::env::args().any(|a| a == "--fast");
    if rk6 && !fast {
        eprintln!("--rk6 takes --fast (the reference-scheme plant loop is RK4) or --openloop");
        std::process::exit(2);
    }
    let m =
        Machine::new(MotorParams::default(), MechParams::default()).expect("Table 1 parameters are valid");
    let mut best = f64::INFINITY;
    let mut x = MachineState::default();
    for _ in 0..repeats {
        let t = Instant::now();
        x = if fast {
            black_box(run_fast(black_box(&m), black_box(steps), black_box(substeps), method))
        } else {
            black_box(run(black_box(&m), black_box(steps), black_box(substeps)))
        };
        best = best.min(t.elapsed().as_secs_f64());
    }
    let o = m.outputs(&x);
    println!(
        "{{\"engine\":\"evtraction\",\"solver\":\"{name}x{substeps}{}\",\"steps\":{steps},\"seconds\":{best:.6},\
\"steps_per_s\":{:.1},\"final_speed_mech\":{:.6},\"final_i_d\":{:.6},\"final_i_q\":{:.6}}}",
        if fast { "-fast" } else { "" },
        f64::from(steps) / best,
        x.speed_mech,
        o.i_dq.d,
        o.i_dq.q
    );
}
