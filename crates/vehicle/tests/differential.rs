//! Electric differential against the kinematic formulas (spec vehicle §5.2, §5.3).

use numerics::gateway as math;
use vehicle::differential::{EdMode, effective_wheelbase_m, side_refs, wheel_refs};
use vehicle::wheel::contact_velocity;
use vehicle::{Params, SteeringGeometry};

#[test]
fn side_ratio_is_the_kinematic_formula() {
    let p = Params::paper();
    let (l, d) = (p.wheelbase_m(), p.half_track_m());
    for &delta in &[-0.1, -0.05, -0.01, 0.0, 0.02, 0.05, 0.1] {
        let s = side_refs(&p, 2.0, delta, EdMode::Kinematic);
        let t = math::tan(delta);
        assert!((s.right / s.left - (l + d * t) / (l - d * t)).abs() < 1e-14);
        assert!((0.5 * (s.right + s.left) - 2.0 / p.wheel_radius_m).abs() < 1e-12);
    }
    let r = side_refs(&p, 2.0, 0.1, EdMode::Kinematic);
    assert!((r.right / r.left - 1.0614).abs() < 1e-4);
    // Steady-state yaw: L → L + K_us v².
    let le = effective_wheelbase_m(&p, 20.0, EdMode::SteadyStateYaw);
    assert!((le - (l + p.understeer_gradient() * 400.0)).abs() < 1e-12);
    let s = side_refs(&p, 20.0, 0.02, EdMode::SteadyStateYaw);
    let t = math::tan(0.02);
    assert!((s.right / s.left - (le + d * t) / (le - d * t)).abs() < 1e-14);
    // 1.8× less left/right split than the kinematic ED at 20 m/s (§5.2).
    let k = side_refs(&p, 20.0, 0.02, EdMode::Kinematic);
    let ratio = (k.right - k.left) / (s.right - s.left);
    assert!((ratio - 1.81).abs() < 0.02, "{ratio}");
}

#[test]
fn wheel_refs_equal_kinematic_rolling_speeds_with_ackermann() {
    // Kinematic turning: rear-axle centre at v*, r = v* tan δ/L, no rear lateral slip
    // (v_y = r L_r). With Ackermann angles every wheel then rolls at its wheel_refs speed, with no
    // lateral contact velocity.
    let p = Params { steering: SteeringGeometry::Ackermann, ..Params::paper() };
    let (v, delta) = (2.0, 0.08);
    let r = v * math::tan(delta) / p.wheelbase_m();
    let angles = vehicle::steering::wheel_angles_for(&p, delta);
    let refs = wheel_refs(&p, v, delta, EdMode::Kinematic);
    for (i, &reference) in refs.iter().enumerate() {
        let (x, y) = p.wheel_position_m(i);
        let cv = contact_velocity(v, r * p.lr_m, r, x, y, math::sin_cos(angles[i]));
        assert!(cv.w_mps.abs() < 1e-12, "wheel {i}: w {}", cv.w_mps);
        assert!((cv.u_mps / p.wheel_radius_m - reference).abs() < 1e-12);
    }
    // The rear references are the per-side ED references.
    let s = side_refs(&p, v, delta, EdMode::Kinematic);
    assert_eq!(refs[1], s.right);
    assert_eq!(refs[3], s.left);
}
