//! Steady turning with equal torques (spec vehicle §2.2, §3.4, §6.5 #5, #7): the outer wheels
//! run faster and carry more load; a mirrored input gives the mirrored motion.

use crate::common::H;
use vehicle::{Inputs, Params, State, rhs, rk4_step};

fn steady_turn(delta: f64) -> (State, vehicle::Diagnostics) {
    let p = Params::paper();
    let mut s = State::rolling(&p, 10.0);
    let t = vehicle::resistance::steady_wheel_torques(&p, 10.0);
    let inp = Inputs::from_steering(&p, delta, [t[0], t[0], t[0], t[0]]);
    for _ in 0..50_000 {
        s = rk4_step(&p, &s, &inp, H);
    }
    let d = rhs(&p, &s, &inp).1;
    (s, d)
}

#[test]
fn outer_wheels_faster_and_more_loaded() {
    let (s, d) = steady_turn(0.04);
    eprintln!("left turn: Ω {:?} F_z {:?} r {:.4}", s.wheel_speed, d.fz_n, s.r);
    assert!(s.r > 0.0);
    // Left turn: right wheels (0, 1) are outer.
    assert!(s.wheel_speed[0] > s.wheel_speed[2] && s.wheel_speed[1] > s.wheel_speed[3]);
    assert!(d.fz_n[0] > d.fz_n[2] && d.fz_n[1] > d.fz_n[3]);
    // Equal torques: each wheel rolls at nearly its own contact speed, κ tiny.
    for i in 0..4 {
        let rolling = s.wheel_speed[i] * 0.294;
        assert!((rolling / d.contact_u_mps[i] - 1.0).abs() < 2e-3);
    }
    // Lateral transfer per wheel M h a_y/(2 t_w) (lagged â_y settled).
    let p = Params::paper();
    let lat = 0.5 * (d.fz_n[0] - d.fz_n[2]);
    let expect = p.mass_kg * p.cg_height_m * d.ay_mps2 / (2.0 * p.track_width_m);
    assert!((lat / expect - 1.0).abs() < 1e-4, "{lat} {expect}");
}

#[test]
fn mirrored_steer_gives_mirrored_motion_bit_for_bit() {
    let (a, da) = steady_turn(0.04);
    let (b, db) = steady_turn(-0.04);
    assert_eq!(a.vx, b.vx);
    assert_eq!(a.vy, -b.vy);
    assert_eq!(a.r, -b.r);
    for (i, j) in [(0, 2), (1, 3), (2, 0), (3, 1)] {
        assert_eq!(a.wheel_speed[i], b.wheel_speed[j]);
        assert_eq!(da.fz_n[i], db.fz_n[j]);
        assert_eq!(da.fy_n[i], -db.fy_n[j]);
    }
}

#[test]
fn same_run_twice_is_bit_identical() {
    let (a, _) = steady_turn(0.03);
    let (b, _) = steady_turn(0.03);
    assert_eq!(a, b);
}
