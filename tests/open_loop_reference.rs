//! The plant against `../shared/reference/pmsm_dq_step.csv` and our own exact solution.

use evtraction::open_loop::{OpenLoopConfig, run};
use evtraction_tests::{exact_dq_current, read_csv, reference_dir};
use pmsm::MotorParams;

#[test]
fn matches_reference_csv_to_1e_6_amp_at_every_row() {
    let (h, rows) = read_csv(&reference_dir().join("pmsm_dq_step.csv"));
    let (it, iid, iiq) =
        (0, h.iter().position(|c| c == "id_exact").unwrap(), h.iter().position(|c| c == "iq_exact").unwrap());
    let t_end = rows.last().unwrap()[it];
    let dt = rows[1][it] - rows[0][it];
    let cfg = OpenLoopConfig { t_end_s: t_end, dt_s: dt, ..OpenLoopConfig::default() };
    let ours = run(&cfg).unwrap();
    assert_eq!(ours.len(), rows.len());
    let mut worst = 0.0f64;
    for (o, r) in ours.iter().zip(&rows) {
        assert!((o[0] - r[it]).abs() < 1e-12);
        worst = worst.max((o[1] - r[iid]).abs()).max((o[2] - r[iiq]).abs());
    }
    assert!(worst < 1e-6, "worst current error {worst:e} A");
}

/// Our open-loop cases (Ω [rad/s], v_d [V], v_q [V]): standstill, low speed, Test 1's 400 rad/s,
/// reverse, and past it at 518 rad/s.
pub(crate) const OPEN_LOOP_CASES: [(f64, f64, f64); 5] = [
    (0.0, 10.0, 5.0),
    (50.0, -5.0, 30.0),
    (400.0, -60.0, 190.0),
    (-300.0, 40.0, -150.0),
    (518.0, 0.0, 230.0),
];

#[test]
fn matches_exact_solution_across_speeds_voltages_and_presets() {
    for motor in [MotorParams::table1_reproduce(), MotorParams::table1_stated().scaled(1.3, 0.8, 1.2, 0.9)] {
        for (w, vd, vq) in OPEN_LOOP_CASES {
            let cfg = OpenLoopConfig {
                motor: evtraction::config::MotorConfig::linear(motor),
                speed_mech_rad_s: w,
                vd_v: vd,
                vq_v: vq,
                t_end_s: 0.01,
                dt_s: 1e-4,
                ..Default::default()
            };
            let rows = run(&cfg).unwrap();
            let mut worst = 0.0f64;
            for r in &rows {
                let (id, iq) = exact_dq_current(&motor, motor.p() * w, vd, vq, r[0]);
                worst = worst.max((r[1] - id).abs()).max((r[2] - iq).abs());
            }
            assert!(worst < 1e-6, "w={w} vd={vd} vq={vq}: {worst:e} A");
        }
    }
}

#[test]
fn exact_solution_reproduces_reference_itself() {
    // Guards the test's own exact solution against the independent reference.
    let (h, rows) = read_csv(&reference_dir().join("pmsm_dq_step.csv"));
    let iid = h.iter().position(|c| c == "id_exact").unwrap();
    for r in rows.iter().step_by(7) {
        let (id, _) = exact_dq_current(&MotorParams::default(), 600.0, -20.0, 80.0, r[0]);
        assert!((id - r[iid]).abs() < 1e-8);
    }
}
