//! The accuracy study of the default `fast` integrator against `reference` (spec motor-control
//! Decision "Plant integration (v1.2)", vehicle Decision 11; `docs/PERFORMANCE.md`): open-loop
//! currents against the exact solution, the angle-addition plant against a converged solution,
//! Test 1 windows and Test 2 metrics against `reference` with the spec's tolerance tables.

use crate::digests::{test1_dtc_encoder, test1_paper};
use crate::open_loop_reference::OPEN_LOOP_CASES;
use evtraction::integrator::{IntegratorConfig, Scheme};
use evtraction::metrics::WindowMetrics;
use evtraction::open_loop::{OpenLoopConfig, run};
use evtraction::test1;
use evtraction_tests::{exact_dq_current, read_csv, reference_dir};
use pmsm::{AlphaBeta, Machine, MachineState, MechParams, MotorParams, RkMethod, SwitchState, rk4_step};

/// Worst |i − i_exact| [A] of an open-loop run.
fn open_loop_error(cfg: &OpenLoopConfig) -> f64 {
    let rows = run(cfg).unwrap();
    let m = &cfg.motor;
    let w_e = m.p() * cfg.speed_mech_rad_s;
    rows.iter()
        .map(|r| {
            let (id, iq) = exact_dq_current(m, w_e, cfg.vd_v, cfg.vq_v, r[0]);
            (r[1] - id).abs().max((r[2] - iq).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn open_loop_currents_of_the_fast_scheme_are_within_1e_8_amp_of_the_exact_solution() {
    // The reference CSV case (Ω = 200 rad/s, ω_e = 600 rad/s), against the CSV and the exact
    // solution, with Test 1's n_sub = 4 and Test 2's n_sub = 2.
    let (h, rows) = read_csv(&reference_dir().join("pmsm_dq_step.csv"));
    let (iid, iiq) =
        (h.iter().position(|c| c == "id_exact").unwrap(), h.iter().position(|c| c == "iq_exact").unwrap());
    let t_end = rows.last().unwrap()[0];
    let dt = rows[1][0] - rows[0][0];
    for n_sub in [4, 2] {
        let integrator = IntegratorConfig { n_sub, ..IntegratorConfig::default() };
        let cfg = OpenLoopConfig { t_end_s: t_end, dt_s: dt, integrator, ..OpenLoopConfig::default() };
        let ours = run(&cfg).unwrap();
        let csv = ours
            .iter()
            .zip(&rows)
            .map(|(o, r)| (o[1] - r[iid]).abs().max((o[2] - r[iiq]).abs()))
            .fold(0.0, f64::max);
        // The CSV is printed to 11 significant digits (≤ 5e-10 A of rounding at these currents).
        println!("CSV case n_sub {n_sub}: {csv:.2e} A from the CSV, {:.2e} A exact", open_loop_error(&cfg));
        assert!(csv < 1e-8, "n_sub {n_sub}: {csv:e} A from the CSV");
        assert!(open_loop_error(&cfg) < 1e-8, "n_sub {n_sub}: {:e} A", open_loop_error(&cfg));
    }
    // Our own cases: n_sub = 4 up to Test 1's 400 rad/s and past it, both presets; n_sub = 2 up
    // to Test 2-HS's 68 rad/s and the CSV's 200 rad/s.
    let cases4 = OPEN_LOOP_CASES;
    let cases2: [(f64, f64, f64); 5] = [
        (0.0, 10.0, 5.0),
        (7.0, -2.0, 12.0),
        (68.0, -20.0, 60.0),
        (200.0, -20.0, 80.0),
        (100.0, -30.0, 120.0),
    ];
    for motor in [MotorParams::table1_reproduce(), MotorParams::table1_stated().scaled(1.3, 0.8, 1.2, 0.9)] {
        for (n_sub, cases) in [(4, &cases4[..]), (2, &cases2[..])] {
            for &(w, vd, vq) in cases {
                let cfg = OpenLoopConfig {
                    motor: evtraction::config::MotorConfig::linear(motor),
                    speed_mech_rad_s: w,
                    vd_v: vd,
                    vq_v: vq,
                    t_end_s: 0.01,
                    dt_s: 1e-4,
                    integrator: IntegratorConfig { n_sub, ..IntegratorConfig::default() },
                    ..Default::default()
                };
                let e = open_loop_error(&cfg);
                println!("open loop n_sub {n_sub} Ω={w} vd={vd} vq={vq}: {e:.2e} A");
                assert!(e < 1e-8, "n_sub {n_sub} Ω={w} vd={vd} vq={vq}: {e:e} A");
            }
        }
    }
}

#[test]
fn angle_addition_plant_with_held_stationary_voltage_is_within_1e_8_amp_of_a_converged_solution() {
    // The Test 1 plant as the fast scheme runs it (4 sub-steps of 5 µs, one sin/cos per 20 µs
    // period) against the reference plant at 1/64 of the step, for 10 ms of a held αβ voltage
    // switching between inverter vectors every period (a fixed pseudo-random sequence).
    let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
    let ts = 20e-6;
    for (w0, theta0) in [(400.0, 0.3), (150.0, 2.0), (-250.0, 5.5)] {
        let mut fast = m.initial_state(w0, theta0);
        let mut fine = fast;
        let mut worst = 0.0f64;
        let mut seed = 12345u64;
        for _ in 0..500 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let s = [
                SwitchState::V1,
                SwitchState::V2,
                SwitchState::V3,
                SwitchState::V4,
                SwitchState::V5,
                SwitchState::V6,
                SwitchState::V0,
            ][(seed >> 33) as usize % 7];
            let v: AlphaBeta<f64> = s.voltage(400.0);
            fast = fast_period(&m, &fast, v, 5.0, ts, 4, RkMethod::Rk4);
            let h = ts / 256.0;
            for _ in 0..256 {
                fine = rk4_step(&fine, 0.0, h, |_, x| m.derivative(x, v, 5.0));
            }
            let (a, b) = (m.current_dq(fast.psi), m.current_dq(fine.psi));
            worst = worst.max((a.d - b.d).abs()).max((a.q - b.q).abs());
        }
        println!("angle addition Ω0 = {w0}: {worst:.2e} A");
        assert!(worst < 1e-8, "Ω0 = {w0}: {worst:e} A");
    }
}

/// One control period of `ts` [s] of the `fast` scheme's plant with the stationary-frame voltage
/// `v` [V] held and the load torque `load` [N·m]: one sin/cos of θ_e,k, `n` sub-steps of
/// `method` with every stage's voltage rotated by angle addition (as `Test1Sim` integrates it).
fn fast_period(
    m: &Machine,
    x: &MachineState,
    v: AlphaBeta<f64>,
    load: f64,
    ts: f64,
    n: u32,
    method: RkMethod,
) -> MachineState {
    let (_, sc) = m.outputs_and_angle(x);
    let v0 = m.period_voltage(v, sc);
    let mut l = MachineState { theta_mech: 0.0, ..*x };
    for _ in 0..n {
        l = m.substep_rotating_with(&l, v0, load, ts / f64::from(n), method);
    }
    MachineState { theta_mech: x.theta_mech + l.theta_mech, ..l }
}

/// Spec motor-control Decision "Plant integration (v1.2)": Test 1 window tolerances.
fn test1_windows_agree(name: &str, f: &WindowMetrics, r: &WindowMetrics) {
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    let checks = [
        ("speed mean [rad/s]", (f.speed_mean_rad_s - r.speed_mean_rad_s).abs(), 0.03),
        ("torque mean", rel(f.torque_mean_nm, r.torque_mean_nm), 2e-3),
        ("flux mean", rel(f.flux_mean_wb, r.flux_mean_wb), 2e-3),
        ("torque ripple σ", rel(f.torque_ripple_std_pct, r.torque_ripple_std_pct), 0.08),
        ("switching frequency", rel(f.switching_frequency_hz, r.switching_frequency_hz), 0.03),
    ];
    for (what, got, tol) in checks {
        assert!(got <= tol, "{name} {what}: fast {got:e} from reference (tolerance {tol:e})\n{f:?}\n{r:?}");
    }
}

#[test]
fn test1_windows_of_the_fast_scheme_are_within_the_spec_tolerances_of_reference() {
    for (name, make) in [
        ("paper", test1_paper as fn(IntegratorConfig) -> evtraction::config::Test1Config),
        ("dtc_encoder", test1_dtc_encoder),
    ] {
        let (f, _) = test1::run(make(IntegratorConfig::default())).unwrap();
        let (r, _) = test1::run(make(IntegratorConfig::reference())).unwrap();
        assert_ne!(f.trace_sha256, r.trace_sha256);
        test1_windows_agree(&format!("{name} pre"), &f.windows.pre, &r.windows.pre);
        test1_windows_agree(&format!("{name} post"), &f.windows.post, &r.windows.post);
    }
}

#[test]
fn scheme_is_read_from_toml_and_overrides_in_every_scenario() {
    let o = ("integrator.scheme".to_string(), toml::Value::String("reference".into()));
    let c: evtraction::config::Test1Config =
        evtraction::config::load_test1("", std::slice::from_ref(&o)).unwrap();
    assert_eq!(c.integrator.scheme, Scheme::Reference);
    let c = evtraction::test2::load_config("[integrator]\nscheme = \"reference\"\n", &[]).unwrap();
    assert_eq!(c.integrator.scheme, Scheme::Reference);
    let d = evtraction::test2::load_config("", &[]).unwrap();
    assert_eq!((d.integrator.scheme, d.integrator.n_sub), (Scheme::Fast, 2));
    let c: OpenLoopConfig = evtraction::config::load_toml("", &[o]).unwrap();
    assert_eq!(c.integrator.scheme, Scheme::Reference);
    assert!(evtraction::test2::load_config("[integrator]\nscheme = \"rk45\"\n", &[]).is_err());
}

/// The Test 2 metrics vehicle Decision 11 compares, with their tolerances and whether the
/// tolerance is relative: (name, value, tolerance, relative).
pub(crate) fn test2_table(m: &evtraction::test2::Test2Metrics) -> Vec<(String, f64, f64, bool)> {
    let straight = m.straight.as_ref().expect("a full Test 2 reaches the straight window");
    let mut t = vec![("straight speed".to_string(), straight.speed_mean_mps, 1e-3, true)];
    for (j, turn) in m.turns.iter().enumerate() {
        let turn = turn.as_ref().expect("a full Test 2 reaches both turn windows");
        t.push((format!("turn {j} yaw-rate mean"), turn.yaw_rate_mean_radps, 5e-4, true));
        t.push((format!("turn {j} outer/inner ratio"), turn.outer_inner_speed_ratio, 1e-4, true));
        t.push((format!("turn {j} outer load gain [N]"), turn.outer_load_gain_n, 0.5, false));
        for (i, x) in turn.torque_mean_nm.iter().enumerate() {
            t.push((format!("turn {j} M{} torque mean", i + 1), *x, 0.01, true));
        }
    }
    for (i, x) in straight.torque_mean_nm.iter().enumerate() {
        t.push((format!("straight M{} torque mean", i + 1), *x, 0.01, true));
    }
    t.push(("friction utilisation".to_string(), m.friction_utilisation_max, 1e-3, false));
    t
}

/// Checks `fast` against `reference` with vehicle Decision 11's tolerances. The switching of the
/// hysteresis drives is chaotic: where `reference` itself moves by more than the tolerance under
/// the spec's own probe (R_s × (1 ± 2e-6), motor-control Decision "Plant integration"), the bound
/// is twice the larger move (`docs/PERFORMANCE.md` lists which metrics these are and by how much).
fn test2_agrees(name: &str, variant: evtraction::test2::Variant, fast: &evtraction::test2::Test2Metrics) {
    let (r, _) = match variant {
        evtraction::test2::Variant::Paper => crate::test2::paper_reference(),
        evtraction::test2::Variant::Hs => crate::test2::hs_reference(),
    };
    let probe = |k: f64| {
        let mut cfg = evtraction::test2::Test2Config::preset(variant);
        cfg.integrator = IntegratorConfig::reference();
        cfg.motor.rs_ohm *= 1.0 + k;
        test2_table(&evtraction::test2::run(cfg).unwrap().0)
    };
    let (tf, tr, tp, tm) = (test2_table(fast), test2_table(r), probe(2e-6), probe(-2e-6));
    let mut bad = Vec::new();
    for (((f, r), p), q) in tf.iter().zip(&tr).zip(&tp).zip(&tm) {
        let d = |x: f64| if f.3 { ((x - r.1) / r.1).abs() } else { (x - r.1).abs() };
        let spread = d(p.1).max(d(q.1));
        let bound = f.2.max(2.0 * spread);
        println!(
            "{name} {:32} fast {:.2e}  probes {:.2e}  tolerance {:.1e}  bound {bound:.1e}",
            f.0,
            d(f.1),
            spread,
            f.2
        );
        if d(f.1) > bound {
            bad.push(format!("{}: {:e} > {bound:e}", f.0, d(f.1)));
        }
    }
    assert!(bad.is_empty(), "{name}:\n{}", bad.join("\n"));
    // Energy residual: the spec's bound, for both schemes.
    assert!(fast.energy_balance_residual_rel < 1e-6, "{}", fast.energy_balance_residual_rel);
    assert!(r.energy_balance_residual_rel < 1e-6, "{}", r.energy_balance_residual_rel);
}

#[test]
fn test2_paper_metrics_of_the_fast_scheme_are_within_the_tolerances_of_reference() {
    let (f, _) = crate::test2::paper();
    test2_agrees("paper", evtraction::test2::Variant::Paper, f);
}

#[test]
fn test2_hs_metrics_of_the_fast_scheme_are_within_the_tolerances_of_reference() {
    let (f, _) = crate::test2::hs();
    test2_agrees("hs", evtraction::test2::Variant::Hs, f);
}

/// `integrator.method = "rk6"` with one sub-step per period (h = T_s = 20 µs), the setting of the
/// gymnasium environments and of the peer comparison at equal accuracy: the open-loop currents
/// against the exact solution (the reference CSV case and Test 1's cases up to 518 rad/s) and
/// the angle-addition plant with a held αβ voltage against a converged solution.
#[test]
fn rk6_with_one_sub_step_per_period_is_more_accurate_than_rk4_with_four() {
    use evtraction::integrator::Method;
    let rk6 = IntegratorConfig { method: Method::Rk6, n_sub: 1, ..IntegratorConfig::default() };
    let rk4 = IntegratorConfig::default();
    let csv_case = |integrator| OpenLoopConfig {
        t_end_s: 5e-3,
        dt_s: 20e-6,
        speed_mech_rad_s: 200.0,
        vd_v: -20.0,
        vq_v: 80.0,
        integrator,
        ..OpenLoopConfig::default()
    };
    let (e6, e4) = (open_loop_error(&csv_case(rk6)), open_loop_error(&csv_case(rk4)));
    println!("CSV case: rk6 x 1 {e6:.2e} A, rk4 x 4 {e4:.2e} A");
    // GEM's default solver (scipy dopri5) reaches 8.4e-12 A on this case (benches/peers).
    assert!(e6 < 8.4e-12 && e6 < e4, "rk6 x 1 {e6:e} A, rk4 x 4 {e4:e} A");
    for (w, vd, vq) in OPEN_LOOP_CASES {
        let cfg = |integrator| OpenLoopConfig {
            speed_mech_rad_s: w,
            vd_v: vd,
            vq_v: vq,
            t_end_s: 0.01,
            dt_s: 1e-4,
            integrator,
            ..Default::default()
        };
        let (e6, e4) = (open_loop_error(&cfg(rk6)), open_loop_error(&cfg(rk4)));
        println!("open loop Ω={w} vd={vd} vq={vq}: rk6 x 1 {e6:.2e} A, rk4 x 4 {e4:.2e} A");
        assert!(e6 < 1e-10 && e6 <= e4.max(1e-12), "Ω={w}: rk6 x 1 {e6:e} A, rk4 x 4 {e4:e} A");
    }
    let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
    let ts = 20e-6;
    for (w0, theta0) in [(400.0, 0.3), (150.0, 2.0), (-250.0, 5.5), (520.0, 1.1)] {
        let (mut six, mut four) = (m.initial_state(w0, theta0), m.initial_state(w0, theta0));
        let mut fine = six;
        let (mut worst6, mut worst4) = (0.0f64, 0.0f64);
        let mut seed = 12345u64;
        for _ in 0..500 {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let s = SwitchState::ACTIVE[(seed >> 33) as usize % 6];
            let v: AlphaBeta<f64> = s.voltage(400.0);
            six = fast_period(&m, &six, v, 5.0, ts, 1, RkMethod::Rk6);
            four = fast_period(&m, &four, v, 5.0, ts, 4, RkMethod::Rk4);
            let h = ts / 256.0;
            for _ in 0..256 {
                fine = rk4_step(&fine, 0.0, h, |_, x| m.derivative(x, v, 5.0));
            }
            let i = m.current_dq(fine.psi);
            let err = |x: &MachineState| {
                let a = m.current_dq(x.psi);
                (a.d - i.d).abs().max((a.q - i.q).abs())
            };
            worst6 = worst6.max(err(&six));
            worst4 = worst4.max(err(&four));
        }
        println!("angle addition Ω0 = {w0}: rk6 x 1 {worst6:.2e} A, rk4 x 4 {worst4:.2e} A");
        assert!(worst6 < 1e-9 && worst6 < worst4, "Ω0 = {w0}: rk6 x 1 {worst6:e} A, rk4 x 4 {worst4:e} A");
    }
}
