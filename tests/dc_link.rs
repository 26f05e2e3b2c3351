//! The DC link of `[inverter.dc_link]` (`pmsm::dc_link`, `evtraction::dc_link`) in Test 1: the
//! energy balance with the battery, its resistance and the capacitor; the steady sag against
//! R_b ī_dc; the controller's field weakening on the measured v_dc; off by default and refused
//! where it is not modelled (Test 2's links: `tests/test2_dc_link.rs`).

use evtraction::config::{ControllerKind, SpeedSource, Test1Config};
use evtraction::test1;

/// Test 1 (conventional DTC unless `controller`, encoder) shortened to 0.4 s, load step at 0.3 s,
/// with a 400 V battery of `r_b` [Ω] and 500 µF.
fn linked(controller: ControllerKind, r_b: f64) -> Test1Config {
    let mut c = Test1Config::default();
    c.control.controller = controller;
    c.control.speed_source = SpeedSource::Encoder;
    let s = &mut c.scenario;
    s.t_end_s = 0.4;
    s.load_step_s = 0.3;
    (s.window_pre_s, s.window_post_s) = s.default_windows();
    c.inverter.dc_link = Some(pmsm::DcLinkParams {
        battery_emf_v: 400.0,
        battery_resistance_ohm: r_b,
        capacitance_f: 500e-6,
        ..Default::default()
    });
    c
}

#[test]
fn the_energy_balance_closes_with_the_battery_and_the_capacitor() {
    for controller in [ControllerKind::Dtc, ControllerKind::AnnPwm] {
        let (m, _) = test1::run(linked(controller, 0.1)).unwrap();
        let d = m.dc_link.expect("dc-link metrics");
        let e = d.energy;
        eprintln!("{controller:?}: {e:?}");
        assert!(e.battery_j > 0.0 && e.battery_loss_j > 0.0 && e.copper_j > 0.0 && e.mech_j > 0.0);
        assert!(e.residual_relative.abs() < 1e-6, "{controller:?}: {e:?}");
        // The inverter's input equals the machine's side: ∫v_dc i_dc = ΔW_mag + copper + mech.
        let machine = e.magnetic_j + e.copper_j + e.mech_j;
        assert!((e.inverter_j - machine).abs() < 1e-6 * e.inverter_j, "{e:?}");
    }
}

#[test]
fn the_link_sags_by_r_b_times_the_mean_dc_current_and_ripples() {
    let (m, _) = test1::run(linked(ControllerKind::Dtc, 0.1)).unwrap();
    let d = m.dc_link.unwrap();
    for w in [d.pre.unwrap(), d.post.unwrap()] {
        eprintln!("{w:?}");
        // Steady state: E_b − v̄_dc = R_b ī_dc up to the capacitor's R_b C Δv/Δt.
        assert!(w.sag_v > 1.0 && w.i_dc_mean_a > 10.0, "{w:?}");
        assert!((w.sag_v - w.resistive_sag_v).abs() < 1e-3 * w.sag_v, "{w:?}");
        assert!((w.sag_v - w.resistive_sag_v - w.capacitor_term_v).abs() < 1e-9 * w.sag_v);
        // Switching ripple on top of the sag.
        assert!(w.v_dc_max_v - w.v_dc_min_v > 0.5 && w.v_dc_max_v < 400.0, "{w:?}");
    }
    // More load, more sag.
    let (pre, post) = (d.pre.unwrap(), d.post.unwrap());
    assert!(post.i_dc_mean_a > pre.i_dc_mean_a && post.sag_v > pre.sag_v);
    // The stiff link of the same run: the same speed loop result within its ripple.
    let mut stiff = linked(ControllerKind::Dtc, 0.1);
    stiff.inverter.dc_link = None;
    let (s, _) = test1::run(stiff).unwrap();
    assert!(s.dc_link.is_none());
    assert!((s.windows.post.speed_mean_rad_s - m.windows.post.speed_mean_rad_s).abs() < 0.1);
}

#[test]
fn field_weakening_uses_the_measured_link_voltage() {
    // test1-fw's field weakening (R_s neglected, k = 0.95) held at 700 rad/s on a soft link
    // (R_b = 0.5 Ω): ψ_max follows the sagged v_dc, not the 400 V of `v_dc_v`.
    let mut c = evtraction_tests::held_test1_fw([0.40, 0.45], [0.45, 0.5]);
    c.control.fw_stator_resistance = false;
    c.control.fw_voltage_margin = 0.95;
    c.inverter.dc_link = Some(pmsm::DcLinkParams {
        battery_emf_v: 400.0,
        battery_resistance_ohm: 0.5,
        capacitance_f: 500e-6,
        ..Default::default()
    });
    let (m, _) = test1::run(c).unwrap();
    let (fw, dc) = (m.field_weakening.unwrap().post, m.dc_link.unwrap().post.unwrap());
    eprintln!("{fw:?}\n{dc:?}");
    let w_e = 3.0 * m.windows.post.speed_mean_rad_s;
    let expect = 0.95 * dc.v_dc_mean_v / pmsm::Real::sqrt(3.0f64) / w_e;
    let stiff = 0.95 * 400.0 / pmsm::Real::sqrt(3.0f64) / w_e;
    let got = fw.flux_limit_mean_wb.unwrap();
    assert!(dc.sag_v > 5.0, "{dc:?}");
    assert!((got - expect).abs() < 2e-3 * expect, "ψ_max {got} vs {expect} (stiff {stiff})");
    assert!(stiff - got > 0.5 * (stiff - expect), "{got} {stiff}");
}

#[test]
fn off_by_default_and_refused_where_not_modelled() {
    let d = Test1Config::default();
    assert!(d.inverter.dc_link.is_none());
    assert!(!evtraction::config::to_toml(&d).contains("dc_link"));
    let c: Test1Config =
        evtraction::config::load_toml("[inverter.dc_link]\ncapacitance_f = -1.0\n", &[]).unwrap();
    assert!(c.validate().unwrap_err().to_string().contains("inverter.dc_link.capacitance_f"));
    let c: Test1Config =
        evtraction::config::load_toml("[inverter]\ndead_time_s = 1e-6\n[inverter.dc_link]\n", &[]).unwrap();
    assert!(c.validate().unwrap_err().to_string().contains("inverter.dc_link"));
    // A config with the link prints it and reloads to itself.
    let c: Test1Config =
        evtraction::config::load_toml("[inverter.dc_link]\nbattery_resistance_ohm = 0.2\n", &[]).unwrap();
    let text = evtraction::config::to_toml(&c);
    assert!(text.contains("[inverter.dc_link]") && text.contains("battery_resistance_ohm = 0.2"), "{text}");
    assert_eq!(evtraction::config::load_toml::<Test1Config>(&text, &[]).unwrap(), c);
}
