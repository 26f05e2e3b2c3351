//! Force and energy balances (spec vehicle §3.4, §6.5 #1, #10).

use crate::common::{H, paper_run};
use vehicle::{Inputs, LongitudinalTyre, Params, State, rhs, rk4_step};

#[test]
fn normal_loads_sum_to_weight_at_every_step() {
    let run = paper_run();
    eprintln!("max |ΣF_z − Mg|/Mg over every step: {:.3e}", run.max_fz_sum_rel_err);
    assert!(run.max_fz_sum_rel_err <= 1e-9);
    // And on a grade, with a hard launch (loads move a lot).
    let p = Params { grade_rad: 0.05, ..Params::paper() };
    let mut s = State::at_rest();
    let mg = p.mass_kg * p.gravity_mps2 * numerics::gateway::cos(p.grade_rad);
    for _ in 0..20_000 {
        let inp = Inputs::from_steering(&p, 0.03, [p.motor_torque_max_nm; 4]);
        let fz = rhs(&p, &s, &inp).1.fz_n;
        assert!((((fz[0] + fz[2]) + (fz[1] + fz[3])) - mg).abs() / mg <= 1e-9);
        s = rk4_step(&p, &s, &inp, H);
    }
}

/// Relative residual of E_in = ΔE_kin + E_diss (spec vehicle §6.5 #10).
fn relative_residual(p: &Params, start: &State, end: &State) -> f64 {
    end.energy_residual_j(p, start).abs() / (end.energy.drive_j - start.energy.drive_j).abs()
}

#[test]
fn energy_balance_closes_over_test2_vehicle_only() {
    let run = paper_run();
    let rel = relative_residual(&run.p, &run.start, &run.end);
    let e = run.end.energy;
    eprintln!(
        "test2.paper: E_in {:.3} J, ΔE_kin {:.3} J, slip {:.3} drag {:.3} rolling {:.3} friction {:.3} J; residual rel {rel:.3e}",
        e.drive_j,
        run.end.kinetic_energy_j(&run.p) - run.start.kinetic_energy_j(&run.p),
        e.slip_j,
        e.drag_j,
        e.rolling_j,
        e.friction_j
    );
    assert!(rel < 1e-6, "{rel}");
    assert!(e.slip_j > 0.0 && e.drag_j > 0.0 && e.rolling_j > 0.0 && e.friction_j > 0.0);
}

#[test]
fn energy_balance_closes_with_grade_burckhardt_and_saturation() {
    // Uphill launch on a slippery road with a big steer: the friction circle saturates
    // (ρ > 1), every power term is non-zero (spec vehicle §6.5 #10).
    let p = Params {
        grade_rad: 0.03,
        friction_coeff: 0.15,
        burckhardt_c1: 0.18,
        longitudinal_tyre: LongitudinalTyre::Burckhardt,
        ..Params::paper()
    };
    let mut s = State::rolling(&p, 5.0);
    let start = s;
    let mut max_rho = 0.0f64;
    for k in 0..30_000u32 {
        let delta = 0.15 * numerics::gateway::sin(k as f64 * H * 2.0);
        let inp = Inputs::from_steering(&p, delta, [60.0, 60.0, 40.0, 40.0]);
        max_rho = max_rho.max(rhs(&p, &s, &inp).1.friction_use.iter().cloned().fold(0.0, f64::max));
        s = rk4_step(&p, &s, &inp, H);
    }
    let rel = relative_residual(&p, &start, &s);
    eprintln!(
        "grade/Burckhardt/saturated: max ρ {max_rho:.3}, grade work {:.1} J, residual rel {rel:.3e}",
        s.energy.grade_j
    );
    assert!(max_rho > 1.0, "the case must saturate the friction circle");
    assert!(s.energy.grade_j > 0.0);
    assert!(rel < 1e-6, "{rel}");
}
