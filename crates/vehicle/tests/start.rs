//! Start from rest (spec vehicle §2.4) and coast-down (§6.5 #12).

use crate::common::H;
use vehicle::{Inputs, LongitudinalTyre, Params, State, rhs, rk4_step};

#[test]
fn start_from_rest_is_finite_for_both_tyre_laws() {
    for tyre in [LongitudinalTyre::MagicFormula, LongitudinalTyre::Burckhardt] {
        let p = Params { longitudinal_tyre: tyre, ..Params::paper() };
        let mut s = State::at_rest();
        let inp = Inputs::from_steering(&p, 0.05, [p.motor_torque_max_nm; 4]);
        let mut max_kappa = 0.0f64;
        for _ in 0..10_000 {
            let (_, d) = rhs(&p, &s, &inp);
            for i in 0..4 {
                assert!(d.fx_n[i].is_finite() && d.fy_n[i].is_finite() && d.slip_ratio[i].is_finite());
                max_kappa = max_kappa.max(d.slip_ratio[i].abs());
            }
            s = rk4_step(&p, &s, &inp, H);
        }
        eprintln!("{tyre:?}: after 1 s from rest v_x {:.4} m/s, max |κ| {max_kappa:.4}", s.vx);
        assert!(s.vx > 0.4 && s.vx < 0.5, "{}", s.vx);
        assert!(max_kappa < 0.1);
    }
}

#[test]
fn at_rest_with_no_torque_stays_exactly_at_rest() {
    let p = Params::paper();
    let mut s = State::at_rest();
    let inp = Inputs::from_steering(&p, 0.1, [0.0; 4]);
    for _ in 0..1000 {
        s = rk4_step(&p, &s, &inp, H);
    }
    assert_eq!(s, State::at_rest());
}

#[test]
fn coast_down_deceleration() {
    // Spec §6.5 #12 is for J_m = f_v = 0: 0.078 m/s² at t = 0+, 0.170 after the slip transient.
    let p = Params { motor_inertia_kgm2: 0.0, motor_friction_nms: 0.0, ..Params::paper() };
    let mut s = State::rolling(&p, 20.0);
    let inp = Inputs::from_steering(&p, 0.0, [0.0; 4]);
    let a0 = -rhs(&p, &s, &inp).1.ax_mps2;
    for _ in 0..500 {
        s = rk4_step(&p, &s, &inp, H);
    }
    let d = rhs(&p, &s, &inp).1;
    let a = -d.ax_mps2;
    let ji = p.wheel_spin_inertia_kgm2();
    let rw = p.wheel_radius_m;
    let expect =
        (p.rolling_coeff * p.mass_kg * p.gravity_mps2 + d.drag_n) / (p.mass_kg + 4.0 * ji / (rw * rw));
    eprintln!("coast-down: t=0+ {a0:.4}, t=50 ms {a:.4} (formula {expect:.4})");
    assert!((a0 - 0.078).abs() < 1e-3);
    assert!((a - 0.170).abs() < 2e-3);
    assert!((a / expect - 1.0).abs() < 5e-3);
}
