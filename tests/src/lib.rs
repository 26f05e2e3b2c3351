//! Shared helpers for the integration tests (reference-data location, exact solutions, shortened
//! Test 1 scenarios).

use evtraction::config::{Test1Config, Test1Scenario};
use std::path::PathBuf;

/// The read-only `shared/reference` directory beside the repository.
pub fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference")
}

/// Cuts Test 1's timeline for a test: the end `t_end_s` [s], Ω* = `speed_ref_rad_s` [rad/s], the
/// load `load_nm[0]` stepping to `load_nm[1]` [N·m] at `load_step_s` [s], and the default windows
/// of that timeline ([`Test1Scenario::default_windows`]).
pub fn set_timeline(
    s: &mut Test1Scenario,
    t_end_s: f64,
    speed_ref_rad_s: f64,
    load_step_s: f64,
    load_nm: [f64; 2],
) {
    s.t_end_s = t_end_s;
    s.speed_ref_rad_s = speed_ref_rad_s;
    s.load_initial_nm = load_nm[0];
    s.load_step_s = load_step_s;
    s.load_final_nm = load_nm[1];
    (s.window_pre_s, s.window_post_s) = s.default_windows();
}

/// `test1-fw` held above base speed, ending with the window `post` [s] (windows `pre`, `post`):
/// the speed loop on its torque limit from the start (ramp at 3000 rad/s²) up to Ω* = 700 rad/s
/// = 1.5 × Ω_b, the initial 5 N·m of load throughout (no step inside the run).
pub fn held_test1_fw(pre: [f64; 2], post: [f64; 2]) -> Test1Config {
    let mut c = evtraction::field_weakening::test1_fw_defaults();
    let s = &mut c.scenario;
    s.t_end_s = post[1];
    s.profile = dtc::SpeedProfile::Ramp { accel_rad_s2: 3000.0 };
    s.load_step_s = post[1];
    s.load_final_nm = s.load_initial_nm;
    s.window_pre_s = pre;
    s.window_post_s = post;
    c
}

/// Reads a CSV with a header into (header, rows).
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').map(|s| s.trim().to_string()).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|v| v.trim().parse::<f64>().expect("number")).collect())
        .collect();
    (header, rows)
}

/// Exact solution of the linear dq current model at fixed electrical speed ω_e and constant
/// voltage from zero current (spec motor-control §1.1): i(t) = i_ss + e^{Mt}(i_0 − i_ss), with the
/// closed-form exponential of a 2×2 matrix with complex eigenvalues a ± jb:
/// e^{Mt} = e^{at}[cos(bt) I + sin(bt)/b (M − aI)] (real eigenvalues handled by sinh/cosh).
pub fn exact_dq_current(m: &pmsm::MotorParams, w_e: f64, vd: f64, vq: f64, t: f64) -> (f64, f64) {
    use pmsm::Real;
    let (r, ld, lq, phi) = (m.rs_ohm, m.ld_h, m.lq_h, m.flux_pm_wb);
    // di/dt = M i + c
    let mm = [[-r / ld, w_e * lq / ld], [-w_e * ld / lq, -r / lq]];
    let c = [vd / ld, (vq - w_e * phi) / lq];
    // steady state: M i_ss = −c
    let det = mm[0][0] * mm[1][1] - mm[0][1] * mm[1][0];
    let iss = [(-c[0] * mm[1][1] + c[1] * mm[0][1]) / det, (-mm[0][0] * c[1] + mm[1][0] * c[0]) / det];
    let a = 0.5 * (mm[0][0] + mm[1][1]);
    let disc = a * a - det;
    let (f0, f1) = if disc < 0.0 {
        let b = Real::sqrt(-disc);
        (Real::cos(b * t), Real::sin(b * t) / b)
    } else if disc == 0.0 {
        (1.0, t)
    } else {
        let b = Real::sqrt(disc);
        let (ep, em) = (Real::exp(b * t), Real::exp(-b * t));
        (0.5 * (ep + em), 0.5 * (ep - em) / b)
    };
    let ea = Real::exp(a * t);
    let e = [
        [ea * (f0 + f1 * (mm[0][0] - a)), ea * f1 * mm[0][1]],
        [ea * f1 * mm[1][0], ea * (f0 + f1 * (mm[1][1] - a))],
    ];
    let d0 = [-iss[0], -iss[1]];
    (iss[0] + e[0][0] * d0[0] + e[0][1] * d0[1], iss[1] + e[1][0] * d0[0] + e[1][1] * d0[1])
}
