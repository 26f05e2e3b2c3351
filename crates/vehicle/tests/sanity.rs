//! Spec vehicle §6.5 sanity checks that need no motors, on vehicle-only runs of `test2.paper` and
//! `test2.hs` with the ideal per-wheel PI speed law of `common` (its steady state is the
//! shared-inverter "sides locked" state). Checked: #1, #3 (independent-wheel launch figures of
//! §3.4 instead), #4, #5, #6, #7, #8, #9, #10 (in `balances`), #11, #12 (in `start`), #13. Not
//! checked: #2 (master/slave torque split of the shared inverter needs the motors); the launch is
//! checked against the independent-wheel figure 0.455 m/s² instead.

use crate::common::{hs_run, mean, paper_run, rel_close};
use vehicle::scenario::sanity as sv;

#[test]
fn s1_static_loads() {
    let fz = paper_run().samples[0].d.fz_n;
    eprintln!("static F_z {fz:?}");
    for i in [0, 2] {
        assert!((fz[i] - sv::STATIC_FZ_FRONT_N).abs() < 0.1);
    }
    for i in [1, 3] {
        assert!((fz[i] - sv::STATIC_FZ_REAR_N).abs() < 0.1);
    }
}

#[test]
fn s2_s3_launch_independent_wheels_at_tmax() {
    let run = paper_run();
    let x = run.at(2.0);
    let ax = mean(run, 1.5, 2.5, |s| s.d.ax_mps2);
    eprintln!("launch: T {:?}, a_x {ax:.4}, F_z {:?}, v_x(2 s) {:.3}", x.torque, x.d.fz_n, x.s.vx);
    assert!(x.torque.iter().all(|&t| t == run.p.motor_torque_max_nm));
    // With J_m = 0.02: (4·65.55/R_w − C_rr M g − drag)/(M + ΣJ_i/R_w²) ≈ 0.455.
    assert!((ax - sv::LAUNCH_AX_INDEPENDENT_MPS2).abs() < 0.003, "{ax}");
    let (front, rear) = sv::LAUNCH_FZ_INDEPENDENT_N;
    assert!((x.d.fz_n[0] - front).abs() < 2.0 && (x.d.fz_n[1] - rear).abs() < 2.0);
    // Front loses exactly what the rear gains.
    let st = &run.samples[0].d.fz_n;
    assert!(((st[0] - x.d.fz_n[0]) - (x.d.fz_n[1] - st[1])).abs() < 1e-9);
}

#[test]
fn s4_straight_running_symmetric_and_torque_split() {
    let run = paper_run();
    for x in run.window(5.0, 6.0) {
        assert_eq!(x.s.vy, 0.0);
        assert_eq!(x.s.r, 0.0);
        assert!(x.d.fy_n.iter().all(|f| f.abs() < 1e-9));
        assert_eq!((x.d.fy_n[0] + x.d.fy_n[2]) + (x.d.fy_n[1] + x.d.fy_n[3]), 0.0);
    }
    let t: [f64; 4] = core::array::from_fn(|i| mean(run, 5.5, 6.0, |s| s.torque[i]));
    let total: f64 = t.iter().sum();
    eprintln!("straight 2 m/s torques {t:?}, total {total:.3}");
    let (tf, tr) = sv::STRAIGHT_TORQUE_2MPS_NM;
    assert!((t[0] - tf).abs() < 0.3 && (t[2] - tf).abs() < 0.3);
    assert!((t[1] - tr).abs() < 0.3 && (t[3] - tr).abs() < 0.3);
    // Total R_w(C_rr M g + F_aero) = 45.4 N m plus the motor friction 4·f_v·Ω.
    let friction = 4.0 * run.p.wheel_friction_nms() * run.at(6.0).s.wheel_speed[0];
    assert!((total - friction - 45.4).abs() < 0.05, "{total}");
}

#[test]
fn s5_s6_s7_s13_test2_hold() {
    let run = paper_run();
    // Turn 1 (right, δ = −0.05) hold, last 2 s.
    let (t0, t1) = (9.5, 11.5);
    let w: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.s.wheel_speed[i]));
    let r = mean(run, t0, t1, |s| s.s.r);
    let vx = mean(run, t0, t1, |s| s.s.vx);
    let ay = mean(run, t0, t1, |s| s.d.ay_mps2);
    let fx: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.d.fx_n[i]));
    let tq: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.torque[i]));
    let fz: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.d.fz_n[i]));
    eprintln!("hold 1: Ω {w:?} r {r:.5} v_x {vx:.4} a_y {ay:.5} F_x {fx:?} T {tq:?} F_z {fz:?}");
    assert!(run.window(t0, t1).all(|x| x.delta == -0.05));
    let refs = run.at(t1).refs;
    assert_eq!((refs[0], refs[2]), (refs[1], refs[3]));
    // #5: left (outer) side faster, ratio (L + d tan|δ|)/(L − d tan|δ|).
    assert!(rel_close(w[2] / w[0], sv::OUTER_INNER_RATIO_005, 5e-3));
    assert!((w[2] - 6.904).abs() < 0.01 && (w[0] - 6.702).abs() < 0.01);
    // #6: |r| ≈ 0.0394 within 2 %, a_y = v_x r within 1 %.
    assert!(r < 0.0 && rel_close(-r, sv::HOLD_YAW_RATE_PAPER_RADPS, 0.02), "{r}");
    assert!(rel_close(ay, vx * r, 0.01));
    // #7: outer (left) wheels gain ≈ 20.5 N each.
    let st = &run.samples[0].d.fz_n;
    let dy = |i: usize| fz[i] - st[i];
    for (outer, inner) in [(2, 0), (3, 1)] {
        assert!(dy(outer) > 0.0 && dy(inner) < 0.0);
        let lat = 0.5 * (fz[outer] - fz[inner]);
        assert!((lat - sv::LATERAL_TRANSFER_N.0).abs() < 1.5, "{lat}");
    }
    // #13: fronts braked, rears driven; front torques small, rears 21-24 N m, master never at T_max.
    let mut front = [fx[0], fx[2]];
    let mut rear = [fx[1], fx[3]];
    front.sort_by(f64::total_cmp);
    rear.sort_by(f64::total_cmp);
    let [(f0, f1), (r0, r1)] = sv::HOLD_SCRUB_FX_N;
    assert!((front[0] - f0).abs() < 5.0 && (front[1] - f1).abs() < 5.0, "{front:?}");
    assert!((rear[0] - r0).abs() < 5.0 && (rear[1] - r1).abs() < 5.0, "{rear:?}");
    assert!(tq[0].abs() < 4.0 && tq[2].abs() < 4.0);
    assert!(tq[1] > 20.0 && tq[1] < 25.0 && tq[3] > 20.0 && tq[3] < 25.0);
}

#[test]
fn s9_mirror_symmetry_of_the_two_turns() {
    let run = paper_run();
    let rmax = run.window(6.0, 13.5).map(|s| s.s.r.abs()).fold(0.0, f64::max);
    let (mut e_r, mut e_w) = (0.0f64, 0.0f64);
    for a in run.window(6.0, 13.4) {
        let b = run.at(a.t + 7.5);
        e_r = e_r.max((a.s.r + b.s.r).abs());
        // Wheels swap M1 ↔ M3, M2 ↔ M4.
        for (i, j) in [(0, 2), (1, 3), (2, 0), (3, 1)] {
            e_w = e_w.max((a.s.wheel_speed[i] - b.s.wheel_speed[j]).abs() / a.s.wheel_speed[i]);
        }
    }
    eprintln!("mirror: max|r1 + r2|/max|r| {:.3e}, wheel speeds {e_w:.3e}", e_r / rmax);
    assert!(e_r / rmax < 2e-3 && e_w < 2e-3);
}

#[test]
fn s11_friction_limit_never_reached() {
    for (name, run) in [("paper", paper_run()), ("hs", hs_run())] {
        let rho = run.samples.iter().flat_map(|s| s.d.friction_use).fold(0.0, f64::max);
        let kappa = run.window(1.0, 1e9).flat_map(|s| s.d.slip_ratio).map(f64::abs).fold(0.0, f64::max);
        eprintln!("{name}: max ρ {rho:.4}, max |κ| after 1 s {kappa:.5}");
        assert!(rho < 1.0);
        assert!(kappa < 0.01);
    }
}

#[test]
fn s6_s7_s8_test2_hs_hold() {
    let run = hs_run();
    let (t0, t1) = (9.5, 11.5);
    let r = mean(run, t0, t1, |s| s.s.r);
    let vy = mean(run, t0, t1, |s| s.s.vy);
    let vx = mean(run, t0, t1, |s| s.s.vx);
    let ay = mean(run, t0, t1, |s| s.d.ay_mps2);
    let fz: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.d.fz_n[i]));
    let fy: [f64; 4] = core::array::from_fn(|i| mean(run, t0, t1, |s| s.d.fy_n[i]));
    let delta: [f64; 4] = vehicle::steering::wheel_angles_for(&run.p, -0.02);
    // Axle lateral force in the body frame.
    let fyb = |i: usize| {
        mean(run, t0, t1, |s| s.d.fx_n[i] * numerics::gateway::sin(delta[i]))
            + fy[i] * numerics::gateway::cos(delta[i])
    };
    let front = fyb(0) + fyb(2);
    let rear = fyb(1) + fyb(3);
    eprintln!(
        "hs hold: r {r:.5} v_y {vy:.5} v_x {vx:.4} a_y {ay:.4} F_z {fz:?} axle F_y {front:.1}/{rear:.1}"
    );
    // #6: right turn, |r| 0.0876 ± 2 %, a_y ≈ 1.75, |v_y| ≈ 0.107 and opposite in sign to r.
    assert!(r < 0.0 && rel_close(-r, sv::HOLD_YAW_RATE_HS_RADPS, 0.02));
    assert!(rel_close(-ay, sv::HOLD_AY_HS_MPS2, 0.02));
    assert!(vy > 0.0 && rel_close(vy, sv::HOLD_VY_HS_MPS, 0.03));
    assert!(rel_close(ay, vx * r, 0.01));
    // #7: lateral transfer ≈ 455 N per wheel to the outer (left) wheels.
    for (outer, inner) in [(2, 0), (3, 1)] {
        let lat = 0.5 * (fz[outer] - fz[inner]);
        assert!(rel_close(lat, sv::LATERAL_TRANSFER_N.1, 0.02), "{lat}");
    }
    // #8: axle lateral forces M a_y L_r/L and M a_y L_f/L (±3 %).
    let (ff, fr) = sv::HS_AXLE_FY_N;
    assert!(rel_close(-front, ff, 0.03) && rel_close(-rear, fr, 0.03));
}
