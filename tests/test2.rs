//! Test 2 (spec vehicle §6.2, §6.5; motor-control §2.3): the four-motor vehicle on two shared
//! inverters, and the master–slave rule on a two-machine bench.

use dtc::pair::{MasterRule, PairDrive, PairInputs, PairSettings, PairSpeedSource};
use evtraction::config::{ObserverConfig, SpeedSource};
use evtraction::integrator::IntegratorConfig;
use evtraction::test2::vehicle::scenario::sanity as sv;
use evtraction::test2::{self, Test2Config, Test2Metrics, Variant};
use pmsm::{AlphaBeta, Machine, MachineState, MechParams, MotorParams, rk4_step};
use std::sync::OnceLock;

type Run = (Test2Metrics, evtraction::trace::Trace);

/// A full 24 s run of a variant with a speed source (the expensive part), once per test binary.
fn cached(cell: &'static OnceLock<Run>, variant: Variant, source: SpeedSource) -> &'static Run {
    cached_with(cell, variant, source, IntegratorConfig::test2_default())
}

/// [`cached`] with the integration scheme given.
fn cached_with(
    cell: &'static OnceLock<Run>,
    variant: Variant,
    source: SpeedSource,
    integrator: IntegratorConfig,
) -> &'static Run {
    cell.get_or_init(|| {
        let mut cfg = Test2Config::preset(variant);
        cfg.control.speed_source = source;
        cfg.integrator = integrator;
        test2::run(cfg).expect("test2 runs")
    })
}

/// `test2.paper`, sensorless, `reference` integrator (the pinned digest and golden).
pub(crate) fn paper_reference() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached_with(&RUN, Variant::Paper, SpeedSource::Mras, IntegratorConfig::reference())
}

/// `test2.hs`, sensorless, `reference` integrator (the pinned digest and golden).
pub(crate) fn hs_reference() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached_with(&RUN, Variant::Hs, SpeedSource::Mras, IntegratorConfig::reference())
}

/// `test2.paper`, sensorless (the default).
pub(crate) fn paper() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached(&RUN, Variant::Paper, SpeedSource::Mras)
}

/// `test2.paper` with the encoder speed source.
pub(crate) fn paper_encoder() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached(&RUN, Variant::Paper, SpeedSource::Encoder)
}

/// `test2.hs`, sensorless (the default).
pub(crate) fn hs() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached(&RUN, Variant::Hs, SpeedSource::Mras)
}

/// `test2.hs` with the encoder speed source.
pub(crate) fn hs_encoder() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    cached(&RUN, Variant::Hs, SpeedSource::Encoder)
}

/// `|got − want| ≤ tol`, with the quantity named in the message.
fn near(what: &str, got: f64, want: f64, tol: f64) {
    assert!((got - want).abs() <= tol, "{what}: {got} (spec {want} ± {tol})");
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
    assert!((m.straight.unwrap().speed_mean_mps - 2.0).abs() < 0.02, "{:?}", m.straight.unwrap());
    // §6.5 #4: with identical left/right inputs the run is mirror-symmetric before the first steer.
    assert!(m.straight.unwrap().vy_abs_max_mps < 1e-12 && m.straight.unwrap().yaw_rate_abs_max_radps < 1e-12);
    let [right, left] = &m.turns.clone().map(Option::unwrap);
    assert_eq!((right.direction, left.direction), ("right", "left"));
    assert!(right.yaw_rate_mean_radps < 0.0 && left.yaw_rate_mean_radps > 0.0);
    for t in &m.turns.clone().map(Option::unwrap) {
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
        assert!((1..=4).contains(&inv.master_final));
    }
    // Decision 3: the front motors are master during the launch.
    assert!(m.launch.front_master_fraction.unwrap().iter().all(|f| *f > 0.5), "{:?}", m.launch);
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
        speed_observer: None,
        rule: MasterRule::LoadAngle,
        angle_hysteresis_rad: 1f64.to_radians(),
        speed_hysteresis_rad_s: 0.05,
        torque_hysteresis_nm: 1.0,
        selection_filter_tau_s: 0.05,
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

/// Vehicle §6.5 #2 and #3 (v1.2, the coupled shared-inverter drive), encoder and sensorless: the
/// launch at T_max (a_x over 0.5–2 s = 0.453 ± 0.004, v_x(2 s) ≈ 0.91, 0.99 v* at 4.36 ± 0.1 s, the
/// slave within 0.1 N·m of the master) and the longitudinal load transfer (fronts 4242, rears
/// 3420 ± 5 N; the front loses what the rear gains).
#[test]
fn test2_launch_and_load_transfer_match_the_coupled_drive() {
    for (name, (m, _)) in [("encoder", paper_encoder()), ("sensorless", paper())] {
        let l = &m.launch;
        let (torque_mean_nm, fz_mean_n) = (l.torque_mean_nm.unwrap(), l.fz_mean_n.unwrap());
        near(&format!("{name} a_x"), l.ax_mean_mps2.unwrap(), sv::COUPLED_LAUNCH_AX_MPS2, 0.004);
        near(&format!("{name} v_x(2 s)"), l.vx_at_2s_mps.unwrap(), sv::COUPLED_VX_AT_2S_MPS, 0.01);
        near(&format!("{name} t_99"), l.t_99pct_s.expect("reaches 0.99 v*"), sv::COUPLED_T99_S, 0.1);
        for side in 0..2 {
            let (f, r) = (torque_mean_nm[2 * side], torque_mean_nm[2 * side + 1]);
            assert!(f > 65.0 && r > 65.0 && (f - r).abs() < 0.1, "{name} launch torques {f} {r}");
            near(&format!("{name} front F_z"), fz_mean_n[2 * side], sv::COUPLED_LAUNCH_FZ_N.0, 5.0);
            near(&format!("{name} rear F_z"), fz_mean_n[2 * side + 1], sv::COUPLED_LAUNCH_FZ_N.1, 5.0);
            let lost = l.static_fz_n[2 * side] - fz_mean_n[2 * side];
            let gained = fz_mean_n[2 * side + 1] - l.static_fz_n[2 * side + 1];
            assert!((lost - gained).abs() < 1e-6 * lost, "{name}: front −{lost} N, rear +{gained} N");
        }
    }
}

/// Vehicle §6.5 #4 (v1.2): the straight split after 5 s of hold, front 11.39, rear 11.38 N·m (± 0.1
/// with the encoder, ± 0.2 sensorless), side total 22.77 ± 0.5; Test 2-HS front 22.0, rear 19.2
/// (± 0.3, encoder).
#[test]
fn test2_straight_split_matches_the_coupled_drive() {
    // Sensorless: `reference` bits (see `test2_master_selection_is_calm`).
    for (name, (m, _), tol) in [("encoder", paper_encoder(), 0.1), ("sensorless", paper_reference(), 0.2)] {
        let t = m.straight.unwrap().torque_mean_nm;
        let (tf, tr) = sv::COUPLED_STRAIGHT_TORQUE_2MPS_NM;
        for side in 0..2 {
            near(&format!("{name} front"), t[2 * side], tf, tol);
            near(&format!("{name} rear"), t[2 * side + 1], tr, tol);
            near(&format!("{name} side total"), t[2 * side] + t[2 * side + 1], 22.77, 0.5);
        }
    }
    let t = hs_encoder().0.straight.unwrap().torque_mean_nm;
    let (tf, tr) = sv::COUPLED_STRAIGHT_TORQUE_HS_NM;
    for side in 0..2 {
        near("2-HS front", t[2 * side], tf, 0.3);
        near("2-HS rear", t[2 * side + 1], tr, 0.3);
    }
}

/// Vehicle §6.5 #13 (v1.2, encoder): in each turn hold the front and rear torques of a side are
/// equal within 0.3 N·m, the front-minus-rear tyre force is ≈ −9.6 ± 1 N (the rolling-resistance
/// difference over R_w), and the master stays below T_max.
#[test]
fn test2_turn_holds_share_the_side_torque() {
    let (m, _) = paper_encoder();
    for t in &m.turns.clone().map(Option::unwrap) {
        for side in 0..2 {
            let (f, r) = (2 * side, 2 * side + 1);
            assert!((t.torque_mean_nm[f] - t.torque_mean_nm[r]).abs() < 0.3, "{t:?}");
            near(
                &format!("{} turn F_x front − rear", t.direction),
                t.fx_mean_n[f] - t.fx_mean_n[r],
                sv::COUPLED_HOLD_FRONT_MINUS_REAR_FX_N,
                1.0,
            );
        }
        assert!(t.torque_abs_max_nm < 65.55, "{t:?}");
    }
}

/// Vehicle §6.5 #14 (v1.2): master selection is calm, in both variants — with the encoder at most
/// one change per inverter, sensorless at most 10, and the sensorless straight split within
/// ± 0.2 N·m of the encoder split.
#[test]
fn test2_master_selection_is_calm() {
    // The sensorless straight-window torque means are chaotic: the spec's own probe
    // (R_s × (1 ± 2e-6)) moves them by 0.53 N·m (paper) and 0.22 N·m (HS) in `reference`
    // (tests/integrator.rs), so the 0.2 N·m comparison holds the `reference` bits; `fast` is held
    // to `reference` in tests/integrator.rs.
    for (variant, (enc, _), (mras, _)) in
        [("paper", paper_encoder(), paper_reference()), ("hs", hs_encoder(), hs_reference())]
    {
        for (e, s) in enc.inverters.iter().zip(&mras.inverters) {
            assert!(e.master_switches <= 1, "{variant} encoder {}: {}", e.side, e.master_switches);
            assert!(s.master_switches <= 10, "{variant} sensorless {}: {}", s.side, s.master_switches);
        }
        for i in 0..4 {
            let (e, s) = (enc.straight.unwrap().torque_mean_nm[i], mras.straight.unwrap().torque_mean_nm[i]);
            near(&format!("{variant} sensorless M{} against the encoder", i + 1), s, e, 0.2);
        }
    }
}

/// Vehicle Decision 10 (speed-loop inertia J_loop = 35.06 kg·m² at road speed), in both variants,
/// encoder and sensorless: the torque command is steady in the straight, σ(T*) ≤ 1 N·m (sensorless
/// Test 2-HS: 10.1 N·m with the MRAS speed straight into the loop, 0.07 N·m with the mechanical
/// speed observer, the default), and it has no limit cycle: T*'s largest spectral line holds less
/// than half of its variance, or it is the forced line of the DTC's sector ripple at 6 f_e (it
/// follows the speed: 15, 19, 24 Hz at 1.5, 2, 2.5 m/s), not a loop oscillation. Test 2-HS holds
/// 20 m/s.
#[test]
fn test2_speed_loop_is_steady_and_has_no_limit_cycle() {
    for (name, (m, _)) in [
        ("paper encoder", paper_encoder()),
        ("paper sensorless", paper()),
        ("hs encoder", hs_encoder()),
        ("hs sensorless", hs()),
    ] {
        let s = m.straight.unwrap();
        for side in 0..2 {
            let (sd, f, frac) =
                (s.torque_ref_std_nm[side], s.torque_ref_peak_hz[side], s.torque_ref_peak_fraction[side]);
            assert!(sd <= 1.0, "{name}: σ(T*) = {sd} N·m: {s:?}");
            assert!(
                frac < 0.5 || (f - s.sector_rate_hz).abs() <= 1.0,
                "{name}: a line at {f} Hz holds {frac} of T*'s variance (sector rate {} Hz)",
                s.sector_rate_hz
            );
        }
        if m.variant == "hs" {
            assert!((s.speed_mean_mps - 20.0).abs() < 0.02, "{name}: {s:?}");
        }
    }
}

/// Vehicle §6.5 #15: no swing-mode growth in any of the four runs — the slave speed difference
/// stays small after the launch and its per-second spread does not grow over the run.
#[test]
fn test2_no_swing_mode_growth() {
    for (name, (m, _)) in [
        ("paper encoder", paper_encoder()),
        ("paper sensorless", paper()),
        ("hs encoder", hs_encoder()),
        ("hs sensorless", hs()),
    ] {
        for inv in &m.inverters {
            assert!(inv.slave_speed_diff_max_after_1s_rad_s < 0.1, "{name} {inv:?}");
            assert!(
                inv.swing_growth_rate_per_s < 0.05,
                "{name} {}: λ = {}",
                inv.side,
                inv.swing_growth_rate_per_s
            );
            assert!(inv.swing_frequency_hz > 0.0 && inv.swing_rms_rad_s < 0.01, "{name} {inv:?}");
        }
    }
}

/// Vehicle §6.5 (v1.2) slow relaxation, a long test (`cargo test -p evtraction-tests --release --
/// --ignored relaxation`, ≈ 10⁷ control steps): holding 2 m/s straight for 200 s with the encoder,
/// the split moves from ≈ 11.39/11.38 N·m toward the F_z-proportional 12.81/9.96 N·m of the locked
/// wheels; at 195–200 s it agrees with the independent one-side run
/// `shared_inverter_side_relaxation.csv` (12.18/10.59 N·m at 200 s) within 0.3 N·m.
#[test]
#[ignore = "long: 200 s of simulated time"]
fn test2_straight_split_relaxation_toward_the_locked_split() {
    let mut cfg = Test2Config::preset(Variant::Paper);
    cfg.control.speed_source = SpeedSource::Encoder;
    cfg.scenario.peak_steer_rad = Some(0.0);
    cfg.scenario.t_end_s = 200.0;
    cfg.scenario.straight_window_s = [195.0, 200.0];
    cfg.output.decimation = 1000;
    let (m, _) = test2::run(cfg).expect("relaxation run");
    let (_, rows) = evtraction_tests::read_csv(
        &evtraction_tests::reference_dir().join("shared_inverter_side_relaxation.csv"),
    );
    // Columns: t, …, T_front (6), T_rear (7); mean over the reference samples in [195, 200] s.
    let w: Vec<&Vec<f64>> = rows.iter().filter(|r| (195.0..=200.0).contains(&r[0])).collect();
    let mean = |c: usize| w.iter().map(|r| r[c]).sum::<f64>() / w.len() as f64;
    let (ref_f, ref_r) = (mean(6), mean(7));
    let t = m.straight.unwrap().torque_mean_nm;
    for side in 0..2 {
        let (f, r) = (t[2 * side], t[2 * side + 1]);
        near("front at 195–200 s", f, ref_f, 0.3);
        near("rear at 195–200 s", r, ref_r, 0.3);
        // Moving toward 12.81/9.96 from the 5–6 s split (0.01 N·m apart).
        assert!(f - r > 1.0 && f < 12.81 && r > 9.96, "split {f}/{r}");
    }
}
