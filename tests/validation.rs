//! Bad input gets a clear error naming the field; divergence stops with the time.

use evtraction::EngineError;
use evtraction::config::{Test1Config, load_toml};
use evtraction::test1;

fn err_of(toml: &str) -> String {
    match load_toml::<Test1Config>(toml, &[]) {
        Err(e) => e.to_string(),
        Ok(c) => match test1::Test1Sim::new(c) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {toml}"),
        },
    }
}

#[test]
fn bad_fields_are_named() {
    for (toml, field) in [
        ("[motor]\nld_h = 0.0\n", "motor.ld_h"),
        ("[motor]\nlq_h = -1e-3\n", "motor.lq_h"),
        ("[motor]\nrs_ohm = -0.1\n", "motor.rs_ohm"),
        ("[motor]\nrs_ohm = nan\n", "motor.rs_ohm"),
        ("[motor]\nflux_pm_wb = inf\n", "motor.flux_pm_wb"),
        ("[inverter]\nv_dc_v = 0.0\n", "inverter.v_dc_v"),
        ("[control]\ncontrol_period_s = 0.0\n", "control.control_period_s"),
        ("[control]\ncontrol_period_s = 1.5e-3\n", "control.control_period_s"),
        ("[scenario]\nt_end_s = -1.0\n", "scenario.t_end_s"),
        ("[scenario]\nt_end_s = 0.0\n", "scenario.t_end_s"),
        ("[mechanics]\ninertia_kgm2 = 0.0\n", "mechanics.inertia_kgm2"),
        ("[control.smc]\nc_per_s = -5.0\n", "smc.c_per_s"),
        ("[motor]\nwhatever = 1.0\n", "whatever"),
        ("[motor]\npreset = \"nope\"\n", "motor.preset"),
        ("[bogus_section]\nx = 1\n", "bogus_section"),
    ] {
        let e = err_of(toml);
        assert!(e.contains(field), "{toml:?} -> {e}");
    }
}

#[test]
fn divergence_stops_with_time() {
    let mut cfg = Test1Config::default();
    cfg.scenario.load_initial_nm = 5000.0; // far beyond T_max: the rotor runs away backwards
    match test1::run(cfg) {
        Err(EngineError::Diverged { t_s, detail, .. }) => {
            assert!(t_s > 0.0 && t_s < 1.0, "{t_s}");
            assert!(detail.contains("speed"), "{detail}");
        }
        other => panic!("expected divergence, got {:?}", other.map(|r| r.0.trace_sha256)),
    }
}
