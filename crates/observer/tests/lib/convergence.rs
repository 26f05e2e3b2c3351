//! Each adaptation law converges from an initial speed error, θ̂(0) right (spec §5.2–§5.4),
//! at fixed speeds below and above 279 rad/s mechanical, where `Identity` loses its SPR guarantee.

use crate::harness::{Rig, TS, Trace, run_f64};
use observer::{Discretisation, Mras, MrasLaw, MrasParams};
use pmsm::{AlphaBeta, Dq};

const LAWS: [MrasLaw; 3] = [MrasLaw::Weighted, MrasLaw::Paper28, MrasLaw::Identity];
/// Operating point: a typical MTPA-ish current at ≈ 15 N·m.
const I_OP: Dq<f64> = Dq { d: -20.0, q: 40.0 };
/// 100 ms runs (5000 periods).
const STEPS: usize = 5000;
/// Convergence tolerances: 0.5 rad/s mechanical, 2 mrad electrical.
const TOL_SPEED: f64 = 0.5;
const TOL_ANGLE: f64 = 2e-3;

fn check(law: MrasLaw, disc: Discretisation, speed_mech: f64, speed_mech0: f64, zero_current: bool) -> f64 {
    let p =
        MrasParams::<f64> { law, discretisation: disc, speed_elec0: 3.0 * speed_mech0, ..Default::default() };
    let mut m = Mras::new(p).unwrap();
    let (tr, _) = run_f64(&mut m, speed_mech, I_OP, zero_current, STEPS);
    let ts = tr.settling_s(TOL_SPEED, TOL_ANGLE);
    let from = STEPS - 500; // last 10 ms
    let (mean_w, max_w) = Trace::stats(&tr.speed_err, from);
    let (mean_t, max_t) = Trace::stats(&tr.angle_err, from);
    println!(
        "{law:?}/{disc:?} Ω={speed_mech} Ω̂(0)={speed_mech0} i0={}: settling {:?} ms, last 10 ms \
         e_Ω mean {mean_w:.2e} max {max_w:.2e} rad/s, e_θ mean {mean_t:.2e} max {max_t:.2e} rad",
        if zero_current { "0" } else { "ss" },
        ts.map(|t| t * 1e3)
    );
    let ts = ts.unwrap_or_else(|| {
        panic!("{law:?} did not converge at Ω = {speed_mech}: {max_w} rad/s, {max_t} rad")
    });
    assert!(ts < 0.08, "{law:?} at Ω = {speed_mech}: settling {ts} s");
    ts
}

#[test]
fn every_law_converges_from_a_20_percent_speed_error() {
    for law in LAWS {
        for speed in [100.0, 200.0, 400.0, -250.0] {
            for factor in [0.8, 1.2] {
                check(law, Discretisation::ForwardEuler, speed, factor * speed, false);
            }
        }
    }
}

#[test]
fn every_law_converges_from_the_spec_start_omega_hat_zero() {
    // §5.3: ω̂_e(0) = 0 while the rotor already turns (a flying start), θ̂(0) right.
    for law in LAWS {
        for speed in [150.0, 400.0] {
            check(law, Discretisation::ForwardEuler, speed, 0.0, false);
        }
    }
}

#[test]
fn converges_through_the_electrical_transient_from_zero_current() {
    // Voltage switched on at k = 0 with the machine at zero current.
    for law in LAWS {
        check(law, Discretisation::ForwardEuler, 400.0, 360.0, true);
    }
}

#[test]
fn exact_zoh_discretisation_converges_too() {
    for law in LAWS {
        check(law, Discretisation::ExactZoh, 400.0, 320.0, false);
    }
}

#[test]
fn f32_instance_converges_like_f64() {
    for (speed, speed0) in [(400.0, 320.0), (150.0, 180.0)] {
        let p64 = MrasParams::<f64> { speed_elec0: 3.0 * speed0, ..Default::default() };
        let mut m32 = Mras::<f32>::new(p64.cast()).unwrap();
        let mut m64 = Mras::<f64>::new(p64).unwrap();
        let mut rig = Rig::new(speed, 0.0, I_OP, false);
        let (mut t32, mut t64) = (Trace::default(), Trace::default());
        for _ in 0..STEPS {
            let ((e32, e64), th, sp) = rig.step(|i, v| {
                let c = |x: AlphaBeta<f64>| AlphaBeta::new(x.alpha as f32, x.beta as f32);
                (m32.update(c(i), c(v)), m64.update(i, v))
            });
            t32.push(e32.speed_mech as f64, e32.theta_elec as f64, sp, th);
            t64.push(e64.speed_mech, e64.theta_elec, sp, th);
        }
        let s32 = t32.settling_s(TOL_SPEED, TOL_ANGLE);
        let s64 = t64.settling_s(TOL_SPEED, TOL_ANGLE);
        let (_, max_w) = Trace::stats(&t32.speed_err, STEPS - 500);
        let (mean_t, max_t) = Trace::stats(&t32.angle_err, STEPS - 500);
        println!(
            "f32 Ω={speed}: settling {:?} ms (f64 {:?} ms), last 10 ms max e_Ω {max_w:.2e}, e_θ mean \
             {mean_t:.2e} max {max_t:.2e}",
            s32.map(|t| t * 1e3),
            s64.map(|t| t * 1e3)
        );
        let (s32, s64) = (s32.expect("f32 converges"), s64.unwrap());
        assert!((s32 - s64).abs() < 50.0 * TS, "f32 {s32} vs f64 {s64}");
    }
}

#[test]
fn same_run_twice_is_bit_identical() {
    let run = || {
        let mut m = Mras::new(MrasParams::<f64> { speed_elec0: 900.0, ..Default::default() }).unwrap();
        let mut rig = Rig::new(400.0, 0.3, I_OP, false);
        let mut out = Vec::new();
        for _ in 0..500 {
            let (e, _, _) = rig.step(|i, v| m.update(i, v));
            out.push((e.speed_elec.to_bits(), e.theta_elec.to_bits(), e.epsilon.to_bits()));
        }
        out
    };
    assert_eq!(run(), run());
}

#[test]
fn low_speed_is_the_known_weakness_slow_angle_recovery() {
    // Spec §5.5: the restoring action on the angle scales with the back-EMF. At 30 rad/s the
    // initial angle kick (the model starts at zero current while the machine carries 45 A, so
    // K_p ε swings ω̂ by hundreds of rad/s for a few periods) decays with a time constant of a
    // few hundred ms instead of a few ms; the estimate stays bounded.
    let p = MrasParams::<f64> { speed_elec0: 3.0 * 24.0, ..Default::default() };
    let mut m = Mras::new(p).unwrap();
    let n = 25_000; // 0.5 s
    let (tr, _) = run_f64(&mut m, 30.0, I_OP, false, n);
    let (_, spike) = Trace::stats(&tr.speed_err[..250], 0);
    let (_, max_t) = Trace::stats(&tr.angle_err, 0);
    let (_, max_w) = Trace::stats(&tr.speed_err, 250);
    let settled_100ms = tr.angle_err[5000..].iter().all(|e| e.abs() <= TOL_ANGLE);
    println!(
        "Ω=30: start spike |e_Ω| {spike:.0} rad/s, then max |e_Ω| {max_w:.3} rad/s, max |e_θ| {max_t:.3} rad, \
         e_θ(0.1 s) {:.4}, e_θ(0.5 s) {:.4}",
        tr.angle_err[5000],
        tr.angle_err[n - 1]
    );
    assert!(!settled_100ms, "unexpectedly fast at 30 rad/s");
    assert!(max_t < 0.5 && max_w < 1.0);
    assert!(tr.angle_err[n - 1].abs() < 0.05 && tr.speed_err[n - 1].abs() < 0.2);
}

#[test]
fn flying_start_removes_the_initial_spike() {
    // Same machine already carrying 45 A at 400 rad/s; with init_model_current the model starts
    // on the measured current.
    for init in [false, true] {
        let mut m = Mras::new(MrasParams::<f64> { speed_elec0: 3.0 * 380.0, ..Default::default() }).unwrap();
        let mut rig = Rig::new(400.0, 0.0, I_OP, false);
        let mut tr = Trace::default();
        for k in 0..STEPS {
            let (e, th, sp) = rig.step(|i, v| {
                if init && k == 0 {
                    m.init_model_current(i);
                }
                m.update(i, v)
            });
            tr.push(e.speed_mech, e.theta_elec, sp, th);
        }
        let (_, spike) = Trace::stats(&tr.speed_err, 0);
        let (_, max_t) = Trace::stats(&tr.angle_err, 0);
        let ts = tr.settling_s(TOL_SPEED, TOL_ANGLE).unwrap();
        println!(
            "flying start init={init}: max |e_Ω| {spike:.1} rad/s, max |e_θ| {max_t:.4} rad, settling {:.2} ms",
            ts * 1e3
        );
        if init {
            assert!(spike <= 20.0 + 1e-9 && max_t < 0.05, "{spike} {max_t}");
        } else {
            assert!(spike > 100.0);
        }
    }
}
