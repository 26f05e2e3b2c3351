//! Tyre curves and the friction circle (spec vehicle §3.1, §3.3).

use vehicle::tyre::{burckhardt, friction_circle, magic_formula};
use vehicle::{Inputs, Params, State, rhs};

#[test]
fn magic_formula_peak_and_shape() {
    let (mut kpk, mut mpk) = (0.0, 0.0);
    for k in 0..=100_000 {
        let kappa = k as f64 * 1e-5;
        let mu = magic_formula(10.0, 1.9, 1.0, 0.97, kappa);
        if mu > mpk {
            (kpk, mpk) = (kappa, mu);
        }
    }
    let at1 = magic_formula(10.0, 1.9, 1.0, 0.97, 1.0);
    eprintln!("MF peak {mpk:.6} at κ {kpk:.4}; μ(1) {at1:.4}");
    assert!((mpk - 1.0).abs() < 1e-6);
    assert!((kpk - 0.18).abs() < 0.02);
    assert!((at1 - 0.91).abs() < 0.01);
    // Burckhardt dry asphalt: peak ≈ 1.17 at κ ≈ 0.17.
    let (mut bk, mut bm) = (0.0, 0.0);
    for k in 0..=10_000 {
        let kappa = k as f64 * 1e-4;
        let mu = burckhardt(1.2801, 23.99, 0.52, kappa);
        if mu > bm {
            (bk, bm) = (kappa, mu);
        }
    }
    eprintln!("Burckhardt peak {bm:.4} at κ {bk:.4}");
    assert!((bm - 1.17).abs() < 0.01 && (bk - 0.17).abs() < 0.01);
}

#[test]
fn friction_circle_saturates_and_keeps_direction() {
    let c = friction_circle(1.0, 1000.0, 300.0, 400.0);
    assert_eq!((c.fx_n, c.fy_n), (300.0, 400.0));
    assert!((c.friction_use - 0.5).abs() < 1e-15);
    let c = friction_circle(0.8, 1000.0, 3000.0, -4000.0);
    assert!((c.friction_use - 6.25).abs() < 1e-12);
    assert!((libm_hypot(c.fx_n, c.fy_n) - 800.0).abs() < 1e-9);
    assert!((c.fy_n / c.fx_n + 4.0 / 3.0).abs() < 1e-12);
    let z = friction_circle(1.0, 0.0, 10.0, 10.0);
    assert_eq!((z.fx_n, z.fy_n), (0.0, 0.0));
}

fn libm_hypot(a: f64, b: f64) -> f64 {
    numerics::gateway::sqrt(a * a + b * b)
}

#[test]
fn large_slip_angle_is_limited_by_the_circle_in_rhs() {
    let p = Params::paper();
    let s = State { vy: 3.0, ..State::rolling(&p, 10.0) };
    let (_, d) = rhs(&p, &s, &Inputs::from_steering(&p, 0.0, [0.0; 4]));
    for i in 0..4 {
        assert!(d.friction_use[i] > 1.0);
        let f = libm_hypot(d.fx_n[i], d.fy_n[i]);
        assert!((f - p.friction_coeff * d.fz_n[i]).abs() < 1e-9 * d.fz_n[i]);
    }
}
