//! Test 2 (spec vehicle §6.2, §6.5; motor-control §2.3): the four-motor vehicle on two shared
//! inverters, and the master–slave rule on a two-machine bench.

use dtc::pair::{MasterRule, PairDrive, PairInputs, PairSettings, PairSpeedSource};
use evtraction::config::ObserverConfig;
use evtraction::test2::{self, Test2Config, Test2Metrics, Variant};
use pmsm::{AlphaBeta, Machine, MachineState, MechParams, MotorParams, rk4_step};
use std::sync::OnceLock;

/// The full 24 s `test2.paper` run, shared by the tests below (it is the expensive part).
pub(crate) fn paper() -> &'static (Test2Metrics, evtraction::trace::Trace) {
    static RUN: OnceLock<(Test2Metrics, evtraction::trace::Trace)> = OnceLock::new();
    RUN.get_or_init(|| test2::run(Test2Config::preset(Variant::Paper)).expect("test2.paper runs"))
}

#[test]
fn test2_paper_force_and_energy_balances() {
    let (m, trace) = paper();
    assert_eq!(m.steps, 1_200_000);
    // §6.5 #1: ΣF_z = M g cos θ at every control step (metric) and at every logged row (trace).
    assert!(m.sum_fz_rel_error_max < 1e-9, "{}", m.sum_fz_rel_error_max);
    let mg = 1562.0 * 9.81;
    let fz: Vec<&[f64]> = (1..=4).map(|i| trace.column(&format!("motor/{i}.fz_n")).unwrap()).collect();
    for (r, f1) in fz[0].iter().enumerate() {
        let s = (f1 + fz[2][r]) + (fz[1][r] + fz[3][r]);
        assert!(((s - mg) / mg).abs() < 1e-9, "row {r}: ΣF_z = {s}");
    }
    // §6.5 #1 static loads at t = 0.
    let fz0 = m.launch.static_fz_n;
    for (i, want) in [4311.7, 3349.9, 4311.7, 3349.9].iter().enumerate() {
        assert!((fz0[i] - want).abs() < 0.1, "F_z{} = {}", i + 1, fz0[i]);
    }
    // §6.5 #10 with the electrical side: DC = copper + Δmagnetic + ΔE_kin + E_diss.
    assert!(m.energy_balance_residual_rel < 1e-6, "{:?}", m.energy);
    assert!(m.energy.dc_j > 0.0 && m.energy.copper_j > 0.0);
    let dc: f64 = m.inverters.iter().map(|i| i.dc_energy_j).sum();
    assert!((dc - m.energy.dc_j).abs() <= 1e-9 * dc);
    // §6.5 #11: the friction circle is never reached; small slip after the launch.
    assert!(m.friction_utilisation_max < 1.0 && m.friction_utilisation_max > 0.0);
    assert!(m.slip_abs_max_after_1s < 0.01, "{}", m.slip_abs_max_after_1s);
}

#[test]
fn test2_paper_speed_turns_and_shared_inverters() {
    let (m, _) = paper();
    // Speed tracks 2.0 m/s in the straight window (5–6 s).
    assert!((m.straight.speed_mean_mps - 2.0).abs() < 0.02, "{:?}", m.straight);
    // §6.5 #4: with identical left/right inputs the run is mirror-symmetric before the first steer.
    assert!(m.straight.vy_abs_max_mps < 1e-12 && m.straight.yaw_rate_abs_max_radps < 1e-12);
    let [right, left] = &m.turns;
    assert_eq!((right.direction, left.direction), ("right", "left"));
    assert!(right.yaw_rate_mean_radps < 0.0 && left.yaw_rate_mean_radps > 0.0);
    for t in &m.turns {
        // Outer wheels faster (§6.5 #5, ratio 1.0301 within 0.5 %) and more loaded (#7, ≈ 20.5 N).
        assert!(t.outer_inner_speed_ratio > 1.0, "{t:?}");
        assert!((t.outer_inner_speed_ratio / 1.0301 - 1.0).abs() < 5e-3, "{t:?}");
        assert!((t.outer_inner_speed_ratio_command - 1.0301).abs() < 1e-4);
        assert!(t.outer_load_gain_n > 0.0 && (t.outer_load_gain_n - 20.5).abs() < 2.0, "{t:?}");
        // #6: |r| within ±2 % of the linear bicycle; a_y = v_x r within 1 %.
        let e = t.yaw_rate_mean_radps / t.yaw_rate_linear_radps - 1.0;
        assert!(e.abs() < 0.02, "yaw {e}: {t:?}");
        assert!((t.lateral_accel_mean_mps2 / t.vx_times_yaw_rate_mean_mps2 - 1.0).abs() < 0.01);
        // #13: the master never reaches T_max in the holds.
        assert!(t.torque_abs_max_nm < 65.55, "{t:?}");
    }
    // Slave speed difference is reported and small (the sides are electrically locked).
    for inv in &m.inverters {
        assert!(inv.slave_speed_diff_max_rad_s > 0.0 && inv.slave_speed_diff_max_rad_s < 0.1, "{inv:?}");
        assert_eq!(inv.slave_speed_diff_std_per_second_rad_s.len(), 24);
        assert!(inv.master_switches > 0 && (1..=4).contains(&inv.master_final));
    }
    // Decision 3: the front motors are master during the launch.
    assert!(m.launch.front_master_fraction.iter().all(|f| *f > 0.5), "{:?}", m.launch);
}

#[test]
fn test2_same_config_same_digest() {
    let mut cfg = Test2Config::preset(Variant::Paper);
    cfg.scenario.t_end_s = 0.05;
    let (a, _) = test2::run(cfg).unwrap();
    let (b, _) = test2::run(cfg).unwrap();
    assert_eq!(a.trace_sha256, b.trace_sha256);
    cfg.control.torque_band_nm = 0.4;
    let (c, _) = test2::run(cfg).unwrap();
    assert_ne!(a.trace_sha256, c.trace_sha256);
    // The config layer keeps the Test 2 defaults under a partial [control] table.
    let c = test2::load_config("[control]\ntorque_band_nm = 0.4\n", &[]).unwrap();
    assert_eq!(c.control.speed_source, evtraction::config::SpeedSource::Mras);
    assert!((c.control.smc.inertia_kgm2 - 35.057258).abs() < 1e-9);
    let e = test2::load_config("[scenario]\nbogus = 1\n", &[]).unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
    let mut bad = Test2Config::default();
    bad.scenario.master_dwell_s = -1.0;
    assert!(bad.validate().unwrap_err().to_string().contains("scenario.master_dwell_s"));
}

/// Two machines on one inverter, each on its own shaft with its own constant load (motor-control
/// §2.3 bench): returns (final master, switches, speeds).
fn pair_bench(loads: [f64; 2], initial_master: usize, source: PairSpeedSource) -> (usize, u32, [f64; 2]) {
    let motor = MotorParams::default();
    let mech = MechParams { inertia_kgm2: 0.5, friction_nms: 0.005 };
    let m = Machine::new(motor, mech).unwrap();
    let ts = 20e-6;
    let smc = dtc::SmcParams { inertia_kgm2: 1.0, friction_nms: 0.01, ..dtc::SmcParams::default() };
    let set = PairSettings {
        drive: dtc::DriveSettings::from_motor(&motor, ts, 5, dtc::FluxEstimatorKind::Pure, smc),
        flux_band_wb: 0.002,
        torque_band_nm: 0.5,
        zero_vector: dtc::ZeroVectorMode::MinSwitching,
        mras: ObserverConfig::default().params(&motor, ts, 0.0),
        speed_source: source,
        rule: MasterRule::LoadAngle,
        angle_hysteresis_rad: 1f64.to_radians(),
        speed_hysteresis_rad_s: 0.05,
        torque_hysteresis_nm: 1.0,
        dwell_steps: 50,
        initial_master,
        v_dc_v: 400.0,
        delay_one_sample: false,
    };
    let mut drive = PairDrive::new(set).unwrap();
    let mut x = [m.initial_state(0.0, 0.0); 2];
    let h = ts / 4.0;
    for k in 0..25_000u64 {
        let o: [pmsm::MachineOutputs; 2] = [m.outputs(&x[0]), m.outputs(&x[1])];
        let w_ref = (k as f64 * ts * 400.0).min(40.0);
        let inp = PairInputs {
            i_ab: [o[0].i_ab, o[1].i_ab],
            theta_elec: [o[0].theta_elec, o[1].theta_elec],
            speed_mech: [o[0].speed_mech, o[1].speed_mech],
            speed_ref: w_ref,
            accel_ref: if w_ref < 40.0 { 400.0 } else { 0.0 },
        };
        drive.update(&inp);
        let v: AlphaBeta<f64> = drive.voltage();
        for (j, xj) in x.iter_mut().enumerate() {
            for _ in 0..4 {
                *xj = rk4_step(xj, 0.0, h, |_, s: &MachineState| m.derivative(s, v, loads[j]));
            }
        }
    }
    (drive.master(), drive.master_switches(), [x[0].speed_mech, x[1].speed_mech])
}

#[test]
fn master_is_the_more_loaded_machine() {
    // Motor spec §2.3: in motoring the machine with the larger load angle (the more loaded one) is
    // master, whichever starts as master; the pair stays synchronous.
    for (loads, start) in [([5.0, 25.0], 0), ([25.0, 5.0], 1)] {
        let heavy = if loads[0] > loads[1] { 0 } else { 1 };
        for src in [PairSpeedSource::Encoder, PairSpeedSource::Mras] {
            let (master, switches, w) = pair_bench(loads, start, src);
            assert_eq!(master, heavy, "loads {loads:?} start {start} {src:?}: switches {switches}");
            assert!(switches >= 1);
            // Speed loop on the master; the slave swings about it (its mode is only lightly
            // damped, §2.3) but stays in step.
            assert!((w[0] - 40.0).abs() < 5.0 && (w[1] - 40.0).abs() < 5.0, "{loads:?} {src:?} {w:?}");
        }
    }
}
