//! Test 2 with the DC links of `[inverter.dc_link]` (`evtraction::test2`, docs/INVERTER.md): one
//! battery and capacitor per inverter shared by its two machines, in both integration schemes;
//! each link's energy balance and its input against its machines, the mean sag against R_b ī_dc,
//! the ripple, the two links' independence, the f32 controllers and the PWM legs on the link;
//! validation. The default run without the section is pinned by `tests/digests.rs`.

use evtraction::external::{Action2, ExternalTest2};
use evtraction::integrator::Scheme;
use evtraction::test2::{self, InverterDcLink, Test2Config, Test2Metrics, Test2Sim, Variant};

/// `test2.hs` (flying start at 20 m/s) shortened to `t_end` [s], the straight window its second
/// half, with the default link (400 V, 0.1 Ω, 500 µF) and the integration `scheme`.
fn linked(scheme: Scheme, t_end: f64) -> Test2Config {
    let mut c = Test2Config::preset(Variant::Hs);
    c.integrator.scheme = scheme;
    c.scenario.t_end_s = t_end;
    c.scenario.straight_window_s = [0.5 * t_end, t_end];
    c.inverter.dc_link = Some(pmsm::DcLinkParams::default());
    c
}

fn links(m: &Test2Metrics) -> [InverterDcLink; 2] {
    [0, 1].map(|side| m.inverters[side].dc_link.expect("dc-link metrics"))
}

/// Each link's balance closes, its input is its two machines' electrical input, and the existing
/// balance still closes.
fn assert_balances(m: &Test2Metrics, what: &str) {
    assert!(m.energy_balance_residual_rel < 1e-6, "{what}: {:?}", m.energy);
    for (inv, d) in m.inverters.iter().zip(links(m)) {
        let e = d.energy;
        eprintln!("{what} {}: {e:?}", inv.side);
        assert!(e.battery_j > 0.0 && e.battery_loss_j > 0.0, "{what}: {e:?}");
        assert!(e.residual_relative.abs() < 1e-6, "{what}: {e:?}");
        assert!(e.inverter_machines_relative.abs() < 1e-9, "{what}: {e:?}");
        assert!((e.machines_j - inv.dc_energy_j).abs() <= 1e-12 * e.machines_j.abs(), "{what}");
    }
}

#[test]
fn each_link_balances_and_sags_by_r_b_times_its_mean_current_in_both_schemes() {
    let mut mean_current = Vec::new();
    for scheme in [Scheme::Fast, Scheme::Reference] {
        let (m, _) = test2::run(linked(scheme, 1.0)).unwrap();
        let what = format!("{scheme:?}");
        assert_balances(&m, &what);
        for d in links(&m) {
            let w = d.straight.expect("straight window");
            eprintln!("{what}: {w:?}");
            // Steady state: E_b − v̄_dc = R_b ī_dc up to the capacitor's R_b C Δv/Δt.
            assert!(w.i_dc_mean_a > 10.0 && w.sag_v > 1.0, "{w:?}");
            assert!((w.sag_v - w.resistive_sag_v - w.capacitor_term_v).abs() < 1e-9 * w.sag_v, "{w:?}");
            assert!((w.sag_v - w.resistive_sag_v).abs() < 1e-3 * w.sag_v, "{w:?}");
            // v_dc moves: the switching ripple on top of the sag.
            // (HS straight, period-mean measurement: σ ≈ 1.0 V, range ≈ 4.7 V.)
            assert!(w.v_dc_ripple_std_v > 0.5 && w.v_dc_max_v - w.v_dc_min_v > 2.0, "{w:?}");
            assert!(d.run.unwrap().v_dc_min_v < w.v_dc_mean_v);
            mean_current.push(w.i_dc_mean_a);
        }
    }
    // The two schemes draw the same mean current within 3 % (their DTC trajectories differ).
    let (f, r) = (mean_current[0], mean_current[2]);
    assert!((f - r).abs() < 0.03 * r, "fast {f} A, reference {r} A");
}

#[test]
fn the_two_links_are_independent() {
    // Steered at 20 m/s: the electric differential loads the two sides differently.
    for scheme in [Scheme::Fast, Scheme::Reference] {
        let mut sim = Test2Sim::new(linked(scheme, 0.6)).unwrap();
        sim.set_steering(Some(0.02));
        evtraction::stepper::Stepper::run_to_end(&mut sim).unwrap();
        let (m, _) = sim.finish();
        let what = format!("steered {scheme:?}");
        // Each link fed by its own machines only (its ∫v_dc i_dc against its two machines).
        assert_balances(&m, &what);
        let [a, b] = links(&m).map(|d| d.straight.unwrap());
        eprintln!("{what}: A {a:?}\n B {b:?}");
        assert!((a.i_dc_mean_a - b.i_dc_mean_a).abs() > 0.02 * b.i_dc_mean_a, "{a:?} {b:?}");
        for w in [a, b] {
            assert!((w.sag_v - w.resistive_sag_v).abs() < 2e-3 * w.sag_v, "{w:?}");
        }
        // The side drawing more sags more.
        assert_eq!(a.i_dc_mean_a > b.i_dc_mean_a, a.sag_v > b.sag_v);
    }
}

#[test]
fn the_f32_controllers_and_pwm_legs_run_on_the_links() {
    // The host f32 pair controllers measure v_dc (rounded to f32) like the f64 drives, here with
    // the period mean.
    let mut c = linked(Scheme::Fast, 0.4);
    c.control.precision = evtraction::config::Precision::F32;
    c.inverter.dc_link =
        Some(pmsm::DcLinkParams { measurement: pmsm::DcMeasurement::PeriodMean, ..Default::default() });
    let (m, _) = test2::run(c).unwrap();
    assert_balances(&m, "f32");
    assert!(links(&m)[0].straight.unwrap().sag_v > 1.0);
    // External duty cycles: each sub-step cut at its inverter's edges, the legs at the stage's v_dc.
    for scheme in [Scheme::Fast, Scheme::Reference] {
        let mut x = ExternalTest2::new(Test2Sim::new(linked(scheme, 0.4)).unwrap());
        for k in 0..400u64 {
            let a = if k % 5 == 2 {
                Some(Action2::duties([[0.3, 0.6, (k % 10) as f64 / 10.0], [1.0, 0.0, 0.45]]).unwrap())
            } else {
                None
            };
            x.step(a).unwrap();
        }
        let m = x.sim().metrics();
        assert_balances(&m, &format!("pwm {scheme:?}"));
        let run = links(&m)[1].run.unwrap();
        assert!(run.v_dc_max_v - run.v_dc_min_v > 5.0, "{run:?}");
    }
}

#[test]
fn off_by_default_and_validated_naming_the_field() {
    let d = Test2Config::default();
    assert!(d.inverter.dc_link.is_none());
    assert!(!evtraction::config::to_toml(&d).contains("dc_link"));
    let mut short = d;
    short.scenario.t_end_s = 0.01;
    let (m, _) = test2::run(short).unwrap();
    assert!(m.inverters.iter().all(|i| i.dc_link.is_none()));
    assert!(!serde_json::to_string(&m).unwrap().contains("dc_link"));
    for (text, field) in [
        ("[inverter.dc_link]\ncapacitance_f = 0.0\n", "inverter.dc_link.capacitance_f"),
        ("[inverter.dc_link]\nbattery_resistance_ohm = -0.1\n", "inverter.dc_link.battery_resistance_ohm"),
        ("[inverter.dc_link]\nbattery_emf_v = nan\n", "inverter.dc_link.battery_emf_v"),
    ] {
        let c = test2::load_config(text, &[]).unwrap();
        let e = c.validate().unwrap_err();
        assert_eq!(e.field(), Some(field), "{e}");
        assert!(Test2Sim::new(c).is_err());
    }
    // The section prints and reloads to itself.
    let c = test2::load_config("[inverter.dc_link]\nbattery_resistance_ohm = 0.2\n", &[]).unwrap();
    let text = evtraction::config::to_toml(&c);
    assert!(text.contains("[inverter.dc_link]") && text.contains("battery_resistance_ohm = 0.2"), "{text}");
    assert_eq!(test2::load_config(&text, &[]).unwrap(), c);
}

#[test]
fn a_period_mean_measurement_keeps_the_paper_launch_on_track() {
    // `test2.paper` from rest, 1 s: the pure voltage-model flux estimator at standstill is as
    // sensitive to a voltage error as to an R_s error (1 % of R_s stalls the launch without a
    // link), and v_dc(t_k)·S(k) misses the sag inside the period. The period's mean gives the
    // exact volt-seconds: the launch follows the stiff link's.
    let launch = |link: Option<pmsm::DcLinkParams>| {
        let mut c = Test2Config::preset(Variant::Paper);
        c.scenario.t_end_s = 1.0;
        c.scenario.straight_window_s = [0.5, 1.0];
        c.inverter.dc_link = link;
        test2::run(c).unwrap().0
    };
    let stiff = launch(None);
    let mean = launch(Some(pmsm::DcLinkParams {
        measurement: pmsm::DcMeasurement::PeriodMean,
        ..Default::default()
    }));
    assert_balances(&mean, "paper, period mean");
    // The default measurement ("auto") is the period mean in Test 2: the same run, bit for bit.
    let auto = launch(Some(pmsm::DcLinkParams::default()));
    assert_eq!(format!("{:?}", auto.straight), format!("{:?}", mean.straight));
    assert_eq!(format!("{:?}", links(&auto)), format!("{:?}", links(&mean)));
    assert_eq!(auto.trace_sha256, mean.trace_sha256);
    let (s, m) = (stiff.straight.unwrap(), mean.straight.unwrap());
    eprintln!("v_x stiff {} m/s, linked {} m/s", s.speed_mean_mps, m.speed_mean_mps);
    assert!(s.speed_mean_mps > 0.2 && (m.speed_mean_mps - s.speed_mean_mps).abs() < 0.02 * s.speed_mean_mps);
    let w = links(&mean)[0].straight.unwrap();
    assert!(w.sag_v > 1.0 && (w.sag_v - w.resistive_sag_v).abs() < 1e-3 * w.sag_v, "{w:?}");
    // Test 1's controller samples only.
    let t1 = evtraction::config::load_toml::<evtraction::config::Test1Config>(
        "[inverter.dc_link]\nmeasurement = \"period_mean\"\n",
        &[],
    )
    .unwrap();
    assert_eq!(t1.validate().unwrap_err().field(), Some("inverter.dc_link.measurement"));
}
