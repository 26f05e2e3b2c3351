//! Field weakening above base speed (`[control] field_weakening`, `dtc::field_weakening`) in a
//! closed-loop Test 1: the speed held at 1.5 × base with the flux at the voltage limit, the torque
//! on its current limit against the closed form, no effect below base speed, and the option
//! off by default and refused where it is not modelled.

use dtc::{FieldWeakening, LimitKind, Mtpa};
use evtraction::config::Test1Config;
use evtraction::field_weakening::test1_fw_defaults;
use evtraction::test1::{self, Test1Sim};

/// A shortened `test1-fw` (R̂_s in the voltage limit, k = 1): the speed loop runs on its torque
/// limit from the start (ramp at 3000 rad/s²) up to Ω* = 700 rad/s = 1.5 × Ω_b (466.81 rad/s),
/// 5 N·m of load, a steady window [0.50, 0.55) s.
fn short_fw() -> Test1Config {
    evtraction_tests::held_test1_fw([0.45, 0.5], [0.5, 0.55])
}

#[test]
fn speed_is_held_at_one_and_a_half_base_speed_with_the_flux_at_the_voltage_limit() {
    let c = short_fw();
    let base = dtc::mtpa::base_speed_mech(&c.motor);
    assert!((base - 466.81).abs() < 5e-3, "spec §4.4 base speed: {base}");
    let (m, _) = test1::run(c).unwrap();
    let w = &m.windows.post;
    let fw = m.field_weakening.expect("field-weakening metrics");
    eprintln!("{w:?}\n{fw:?}");
    // Speed held above base: 700 rad/s within 0.5 %.
    assert!(w.speed_mean_rad_s > 1.49 * base, "{}", w.speed_mean_rad_s);
    assert!((w.speed_mean_rad_s - 700.0).abs() < 3.5, "{}", w.speed_mean_rad_s);
    // Flux at the limit: ψ* = ψ_max at every instant, the true |ψ_s| within 2 % of it.
    let f = &fw.post;
    assert_eq!(f.flux_weakened_fraction, 1.0);
    assert!((f.flux_ref_to_limit_mean.unwrap() - 1.0).abs() < 1e-12);
    let ratio = f.flux_to_limit_mean.unwrap();
    assert!((ratio - 1.0).abs() < 0.02, "|ψ|/ψ_max = {ratio}");
    // ψ_max with the R̂_s drop at the window's mean T* (module docs of `dtc::field_weakening`):
    // (V + √(V² − 4ω_e R_s T*/((3/2)p)))/(2ω_e), V = 400/√3; T* ≈ 11.3 N·m holds T_e ≈ 8.6 N·m
    // = 5 N·m + fΩ (the DTC's mean torque sits below T* at this small voltage reserve).
    let (v, we, t) = (400.0 / pmsm::Real::sqrt(3.0f64), 2100.0, f.torque_ref_mean_nm);
    let psi_max = (v + pmsm::Real::sqrt(v * v - 4.0 * we * 0.45 * t / 4.5)) / (2.0 * we);
    assert!((f.flux_limit_mean_wb.unwrap() - psi_max).abs() < 1e-3 * psi_max, "{psi_max}");
    assert!((w.torque_mean_nm - 8.5).abs() < 0.5, "{}", w.torque_mean_nm);
    // Holding 5 N·m + fΩ needs less than T_lim there: the current stays below I_max.
    assert!(f.torque_limited_fraction < 0.05 && f.current_mean_a < 94.0, "{f:?}");
    assert!(fw.max_speed_mech_rad_s.unwrap() > 700.0);
}

#[test]
fn on_the_torque_limit_the_drive_gives_the_current_limited_torque_of_the_closed_form() {
    let (m, _) = test1::run(short_fw()).unwrap();
    let l = m.field_weakening.unwrap().torque_limited;
    eprintln!("{l:?}");
    assert!(l.time_s > 0.1 && l.current_bound_s == l.time_s && l.mtpv_bound_s == 0.0, "{l:?}");
    assert!(l.speed_max_rad_s.unwrap() > 1.4 * 466.81);
    // The plant's current and torque follow the current limit of the closed form
    // (`dtc::field_weakening`): |i| within 5 % of I_max, T_e within 15 % of T_lim (the
    // hysteresis DTC's mean torque sits below T* when the voltage reserve is small).
    let (tl, te) = (l.torque_limit_mean_nm.unwrap(), l.torque_mean_nm.unwrap());
    assert!(te < tl && te > 0.85 * tl, "T_e {te} vs T_lim {tl}");
    let i = l.current_mean_a.unwrap();
    assert!((i - 94.0).abs() < 0.05 * 94.0, "|i| {i} A");
    assert!((l.flux_to_limit_mean.unwrap() - 1.0).abs() < 0.02);
    // The closed form at one speed, R_s neglected: 700 rad/s, k = 0.95: 25.64 N·m at |i| = 94 A.
    let motor = pmsm::MotorParams::default();
    let mtpa = Mtpa::<f64>::new(pmsm::MotorModel::from_motor(&motor), 94.0);
    let fw = FieldWeakening::new(&mtpa, 94.0, 0.95);
    let p = fw.limit_point(fw.flux_limit(400.0, 2100.0).unwrap());
    assert_eq!(p.kind, LimitKind::Current);
    assert!((p.torque - 25.64).abs() < 0.01, "{p:?}");
}

#[test]
fn without_field_weakening_the_drive_cannot_reach_one_and_a_half_base_speed() {
    let mut c = short_fw();
    c.control.field_weakening = false;
    let (m, _) = test1::run(c).unwrap();
    assert!(m.field_weakening.is_none());
    let w = m.windows.post.speed_mean_rad_s;
    assert!(w < 650.0, "{w}");
}

#[test]
fn below_base_speed_field_weakening_changes_no_bit() {
    // The paper's Test 1 runs at 400 rad/s < Ω_b (445 rad/s at k = 0.95): the limits never bind.
    let run = |fw: bool| {
        let mut c = Test1Config::default();
        c.control.controller = evtraction::config::ControllerKind::Dtc;
        c.control.field_weakening = fw;
        let mut sim = Test1Sim::new(c).unwrap();
        for _ in 0..12_500 {
            sim.step().unwrap();
        }
        sim.trace().digest()
    };
    assert_eq!(run(true), run(false));
}

#[test]
fn off_by_default_printed_as_before_and_refused_where_not_modelled() {
    let d = Test1Config::default();
    assert!(!d.control.field_weakening);
    let text = evtraction::config::to_toml(&d);
    assert!(!text.contains("field_weakening") && !text.contains("fw_voltage_margin"), "{text}");
    let (m, _) = {
        let mut c = d;
        let s = &mut c.scenario;
        s.t_end_s = 0.01;
        (s.window_pre_s, s.window_post_s) = s.default_windows();
        test1::run(c).unwrap()
    };
    assert!(serde_json::to_value(&m).unwrap().get("field_weakening").is_none());
    let err = |text: &str| {
        let c: Test1Config = evtraction::config::load_toml(text, &[]).unwrap();
        c.validate().unwrap_err().to_string()
    };
    let e = err("[control]\nfield_weakening = true\nflux_cap = true\n");
    assert!(e.contains("control.field_weakening"), "{e}");
    let e = err("[control]\nfield_weakening = true\nfw_voltage_margin = 1.2\n");
    assert!(e.contains("control.fw_voltage_margin"), "{e}");
    let e = err("[control]\nfield_weakening = true\nprecision = \"f32\"\n");
    assert!(e.contains("control.field_weakening"), "{e}");
    let mut t2 = evtraction::test2::Test2Config::default();
    t2.control.field_weakening = true;
    assert!(t2.validate().unwrap_err().to_string().contains("control.field_weakening"));
    // The scenario's effective config names the option and reloads to itself.
    let text = evtraction::scenario::effective_config("test1-fw", "", &[]).unwrap();
    assert!(text.contains("field_weakening = true"), "{text}");
    let again = evtraction::scenario::load_test1_fw(&text, &[]).unwrap();
    assert_eq!(again, test1_fw_defaults());
}

#[test]
fn a_machine_with_i_max_above_phi_f_over_l_d_runs_on_the_mtpv_limit() {
    // Table 1 with I_max = 350 A > Φ_f/L_d = 274 A and R_s = 0.05 Ω: deep field weakening reaches
    // MTPV before the current limit (the Table 1 machine itself never does, see `dtc`).
    let mut c = test1_fw_defaults();
    c.motor.i_max_a = 350.0;
    c.motor.rs_ohm = 0.05;
    c.observer.speed_mech_max = 400.0;
    let s = &mut c.scenario;
    s.speed_ref_rad_s = 1600.0;
    s.profile = dtc::SpeedProfile::Ramp { accel_rad_s2: 5000.0 };
    s.t_end_s = 0.6;
    s.load_step_s = 0.6;
    s.load_initial_nm = 30.0;
    s.load_final_nm = 30.0;
    s.window_pre_s = [0.4, 0.5];
    s.window_post_s = [0.5, 0.6];
    let (m, _) = test1::run(c).unwrap();
    let fw = m.field_weakening.unwrap();
    let l = fw.torque_limited;
    eprintln!("{l:?}");
    assert!(fw.max_speed_mech_rad_s.is_none());
    assert!(l.mtpv_bound_s > 0.2 && l.current_bound_s < 0.05 * l.mtpv_bound_s, "{l:?}");
    let (tl, te, i) = (l.torque_limit_mean_nm.unwrap(), l.torque_mean_nm.unwrap(), l.current_mean_a.unwrap());
    assert!(te < tl && te > 0.85 * tl, "T_e {te} vs T_lim {tl}");
    assert!(i < 0.8 * 350.0 && i > 274.0 * 0.85, "|i| {i} A: on MTPV, beyond Φ_f/L_d, inside I_max");
    assert!(l.speed_min_rad_s.unwrap() > 2.5 * fw.base_speed_mech_rad_s, "{l:?}");
}
