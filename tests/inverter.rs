//! The non-ideal inverter of `[inverter]` (module `pmsm::nonideal`) in Test 1: the energy balance
//! with the dead time and the conduction drops, the option off by default and refused in Test 2.

use evtraction::config::{ControllerKind, Test1Config};
use evtraction::test1::Test1Sim;
use evtraction_tests::set_timeline;

/// A 60 ms low-speed Test 1 (50 rad/s, the load 15 → 5 N·m at 30 ms) with t_d = 2 µs and the drops.
fn low_speed(controller: ControllerKind) -> Test1Config {
    let mut c = Test1Config::default();
    c.control.controller = controller;
    set_timeline(&mut c.scenario, 0.06, 50.0, 0.03, [15.0, 5.0]);
    c.inverter.dead_time_s = 2e-6;
    c.inverter.switch_v0_v = 1.1;
    c.inverter.switch_r_on_ohm = 0.02;
    c.inverter.diode_vf_v = 0.9;
    c
}

#[test]
fn test1_with_dead_time_and_drops_closes_the_energy_balance() {
    for controller in [ControllerKind::Dtc, ControllerKind::AnnPwm] {
        let mut sim = Test1Sim::new(low_speed(controller)).unwrap();
        while sim.step_index() < sim.steps_total() {
            sim.step().unwrap();
        }
        let e = *sim.inverter_energy().expect("non-ideal inverter in use");
        // W_mag(0) = 0: the run starts at zero current.
        let w = sim.machine().magnetic_energy_j(sim.plant_state().psi);
        let residual = e.dc_j - e.inverter_loss_j - e.copper_j - e.mech_j - w;
        assert!(e.dc_j > 0.0 && e.inverter_loss_j > 0.0 && e.copper_j > 0.0, "{e:?}");
        eprintln!(
            "{controller:?}: residual {:e} relative; speed {} rad/s",
            residual / e.dc_j,
            sim.plant_state().speed_mech
        );
        assert!(residual.abs() < 1e-6 * e.dc_j, "{controller:?}: residual {residual} J of {e:?}");
    }
}

#[test]
fn dead_time_changes_the_run_and_the_default_is_the_ideal_inverter() {
    let d = Test1Config::default();
    assert!(d.inverter.is_ideal());
    assert!(Test1Sim::new(d.clone()).unwrap().inverter_energy().is_none());
    // The paper configuration prints as before (the non-idealities are left out while 0).
    assert!(!evtraction::config::to_toml(&d).contains("dead_time_s"));
    let run = |c: Test1Config| {
        let mut sim = Test1Sim::new(c).unwrap();
        for _ in 0..500 {
            sim.step().unwrap();
        }
        sim.trace().digest()
    };
    let mut ideal = low_speed(ControllerKind::Dtc);
    ideal.inverter = pmsm::InverterParams::default();
    assert_ne!(run(low_speed(ControllerKind::Dtc)), run(ideal));
}

#[test]
fn invalid_or_unsupported_non_idealities_name_the_field() {
    let c: Test1Config = evtraction::config::load_toml("[inverter]\ndead_time_s = -1e-6\n", &[]).unwrap();
    assert!(c.validate().unwrap_err().to_string().contains("inverter.dead_time_s"));
    let c: Test1Config = evtraction::config::load_toml("[inverter]\ndead_time_s = 1e-5\n", &[]).unwrap();
    assert!(c.validate().unwrap_err().to_string().contains("half the control period"));
    let mut t2 = evtraction::test2::Test2Config::default();
    t2.inverter.diode_vf_v = 0.9;
    assert!(t2.validate().unwrap_err().to_string().contains("inverter.diode_vf_v"));
}

/// The figure scenario of docs/INVERTER.md (DTC, encoder, Ω* = 40 rad/s, 5 N·m), shortened to
/// 0.2 s, with t_d = 2 µs: the controller's dead-time compensation t̂_d = t_d removes most of the
/// flux estimator's drift, so the phase current falls back towards the ideal inverter's and the
/// speed holds.
#[test]
fn dead_time_compensation_restores_the_low_speed_current() {
    let cfg = |td: f64, tc: f64| {
        let mut c = Test1Config::default();
        c.control.controller = ControllerKind::Dtc;
        c.control.speed_source = evtraction::config::SpeedSource::Encoder;
        c.control.dead_time_compensation_s = tc;
        c.inverter.dead_time_s = td;
        set_timeline(&mut c.scenario, 0.2, 40.0, 0.1, [5.0, 5.0]);
        c
    };
    let post = |c: Test1Config| evtraction::test1::run(c).unwrap().0.windows.post;
    let (ideal, raw, comp) = (post(cfg(0.0, 0.0)), post(cfg(2e-6, 0.0)), post(cfg(2e-6, 2e-6)));
    eprintln!(
        "I_rms ideal {:.2} A, t_d = 2 µs {:.2} A, compensated {:.2} A; speed {:.2} / {:.2} / {:.2} rad/s",
        ideal.phase_current_rms_a,
        raw.phase_current_rms_a,
        comp.phase_current_rms_a,
        ideal.speed_mean_rad_s,
        raw.speed_mean_rad_s,
        comp.speed_mean_rad_s
    );
    assert!(raw.phase_current_rms_a > 4.0 * ideal.phase_current_rms_a, "{raw:?}");
    assert!(comp.phase_current_rms_a < 1.3 * ideal.phase_current_rms_a, "{comp:?}");
    assert!((comp.speed_mean_rad_s - 40.0).abs() < 0.4, "{comp:?}");
    // Off by default and left out of the printed config.
    let d = Test1Config::default();
    assert_eq!(d.control.dead_time_compensation_s, 0.0);
    assert!(!evtraction::config::to_toml(&d).contains("dead_time_compensation_s"));
}

#[test]
fn invalid_dead_time_compensation_names_the_field() {
    for (toml, why) in [
        ("[control]\ndead_time_compensation_s = -1e-6\n", "must be in"),
        ("[control]\ndead_time_compensation_s = 1e-5\n", "must be in"),
        ("[control]\ndead_time_compensation_s = 1e-6\nprecision = \"f32\"\n", "f64 controller"),
    ] {
        let c: Test1Config = evtraction::config::load_toml(toml, &[]).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("control.dead_time_compensation_s") && e.contains(why), "{toml}: {e}");
    }
}
