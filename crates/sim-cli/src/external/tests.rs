use super::env::{EnvSettings, GymEnv, Test1Env, Test2Env};
use super::*;
use crate::config::load_test1;
use crate::test2::load_config;
use pmsm::math::Real;

fn sim1() -> Test1Sim {
    Test1Sim::new(load_test1("", &[]).unwrap()).unwrap()
}

fn sim2() -> Test2Sim {
    Test2Sim::new(load_config("", &[]).unwrap()).unwrap()
}

/// A fixed, varied action sequence (switch states and duties).
fn action(k: u64) -> Action {
    if k % 7 == 3 {
        Action::duties([0.2, 0.5, (k % 10) as f64 / 10.0]).unwrap()
    } else {
        Action::switch(((k * 5 + k / 9) % 8) as u8).unwrap()
    }
}

#[test]
fn no_action_is_the_built_in_step_and_echoing_the_built_in_decision_too() {
    let mut plain = sim1();
    let mut none = ExternalTest1::new(sim1());
    let mut echo = ExternalTest1::new(sim1());
    for _ in 0..3_000 {
        plain.step().unwrap();
        none.step(None).unwrap();
        let s = echo.observe().unwrap().builtin_switch as u8;
        echo.act(Some(Action::switch(s).unwrap())).unwrap();
    }
    let d = plain.trace().digest();
    assert_eq!(none.sim().trace().digest(), d);
    assert_eq!(echo.sim().trace().digest(), d);
    assert_eq!(none.sim().plant_state(), plain.plant_state());
}

#[test]
fn restore_then_the_same_actions_give_the_same_digest_and_the_log_replays_exactly() {
    let mut x = ExternalTest1::new(sim1());
    for k in 0..800 {
        x.step(Some(action(k))).unwrap();
    }
    x.set_load_torque(Some(2.5));
    // An input between the observation and the action: the observation came first.
    x.observe().unwrap();
    x.set_speed_ref(Some(123.0));
    x.act(Some(action(799))).unwrap();
    x.set_speed_ref(None);
    let snap = x.clone();
    for k in 800..1_600 {
        x.step(Some(action(k))).unwrap();
    }
    let want = x.sim().trace().digest();
    let mut y = snap.clone();
    for k in 800..1_600 {
        y.step(Some(action(k))).unwrap();
    }
    assert_eq!(y.sim().trace().digest(), want);
    assert_eq!(y.sim().plant_state(), x.sim().plant_state());
    // A different continuation from the snapshot differs (the test can fail).
    let mut z = snap;
    z.step(Some(Action::switch(7).unwrap())).unwrap();
    for k in 801..1_600 {
        z.step(Some(action(k))).unwrap();
    }
    assert_ne!(z.sim().trace().digest(), want);
    // Encode → decode → replay.
    let log = EventLog::decode(&x.log().encode()).unwrap();
    assert_eq!(log.events(), x.log().events());
    let r = ExternalTest1::replay(sim1(), &log.events()).unwrap();
    assert_eq!(r.sim().trace().digest(), want);
    assert!(EventLog::decode(b"garbage!").is_err());
}

#[test]
fn invalid_actions_are_typed_errors() {
    assert!(Action::switch(8).is_err());
    assert!(Action::duties([0.5, 1.5, 0.0]).is_err());
    assert!(Action::duties([f64::NAN, 0.0, 0.0]).is_err());
}

#[test]
fn test2_no_action_matches_and_snapshots_are_exact() {
    let mut plain = sim2();
    let mut x = ExternalTest2::new(sim2());
    for _ in 0..400 {
        plain.step().unwrap();
        x.step(None).unwrap();
    }
    assert_eq!(x.sim().trace().digest(), plain.trace().digest());
    let a = |k: u64| {
        if k % 5 == 2 {
            Action2::duties([[0.3, 0.6, (k % 10) as f64 / 10.0], [1.0, 0.0, 0.45]]).unwrap()
        } else {
            Action2::Switch([SwitchState((k % 8) as u8), SwitchState(((k / 3) % 8) as u8)])
        }
    };
    let snap = x.clone();
    for k in 0..300 {
        x.step(Some(a(k))).unwrap();
    }
    let mut y = snap;
    for k in 0..300 {
        y.step(Some(a(k))).unwrap();
    }
    assert_eq!(y.sim().trace().digest(), x.sim().trace().digest());
    assert_ne!(x.sim().trace().digest(), plain.trace().digest());
    let r = ExternalTest2::replay(sim2(), &x.log().events()).unwrap();
    assert_eq!(r.sim().trace().digest(), x.sim().trace().digest());
}

#[test]
fn env_reset_is_deterministic_and_rewards_are_bounded() {
    let mut e = Test1Env::new(load_test1("", &[]).unwrap(), None, EnvSettings::test1()).unwrap();
    let run = |e: &mut Test1Env, seed| {
        e.reset(seed).unwrap();
        let mut obs = vec![0f32; Test1Env::OBS_LEN];
        let mut acc = Vec::new();
        for k in 0..600 {
            let r = e.step(action(k)).unwrap();
            assert!((-1.0..=0.0).contains(&r.reward), "{r:?}");
            e.write_obs(&mut obs);
            assert!(obs.iter().all(|v| (-1.0..=1.0).contains(v)));
            acc.push(r.reward.to_bits());
            if r.terminated {
                break;
            }
        }
        (acc, e.raw().speed_ref_rad_s)
    };
    let a = run(&mut e, 3);
    assert_eq!(run(&mut e, 3), a);
    assert_ne!(run(&mut e, 4).1, a.1);
    let mut v = Test2Env::new(load_config("", &[]).unwrap(), EnvSettings::test2()).unwrap();
    v.reset(1).unwrap();
    let r = v.step(Action2::Switch([SwitchState(3), SwitchState(5)])).unwrap();
    assert!((-1.0..=0.0).contains(&r.reward) && !r.truncated);
}

/// Duties of 0 or 1 hold every leg over the whole period: the same as the switch state.
fn test2_duties_at_the_rails_are_switch_states(cfg: &str) {
    let mk = || ExternalTest2::new(Test2Sim::new(load_config(cfg, &[]).unwrap()).unwrap());
    let (mut s, mut d) = (mk(), mk());
    let legs = |c: u8| [(c >> 2 & 1) as f64, (c >> 1 & 1) as f64, (c & 1) as f64];
    for k in 0..300u64 {
        let c = [(k % 8) as u8, ((k * 3 + 1) % 8) as u8];
        s.step(Some(Action2::switch(c).unwrap())).unwrap();
        d.step(Some(Action2::duties([legs(c[0]), legs(c[1])]).unwrap())).unwrap();
    }
    assert_eq!(s.sim().state(), d.sim().state());
}

#[test]
fn test2_duties_at_the_rails_are_switch_states_in_both_schemes() {
    test2_duties_at_the_rails_are_switch_states("");
    test2_duties_at_the_rails_are_switch_states("[integrator]\nscheme = \"reference\"\n");
}

#[test]
fn skipping_the_built_in_selector_changes_nothing_under_external_switch_states() {
    let mut on = ExternalTest1::new(sim1());
    let mut s = sim1();
    s.set_builtin_selector(false);
    let mut off = ExternalTest1::new(s);
    for k in 0..2_000 {
        let c = ((k * 5 + k / 9) % 8) as u8;
        let a = Action::switch(c).unwrap();
        on.step(Some(a)).unwrap();
        off.step(Some(a)).unwrap();
        let (o1, o2) = (on.observe().unwrap().to_array(), off.observe().unwrap().to_array());
        // Everything but the built-in decision (which repeats the last action when skipped).
        let b = TEST1_OBS_LEN - 4;
        assert_eq!(o1[..b], o2[..b]);
        assert_eq!(o2[b], c as f64);
    }
    assert_eq!(on.sim().trace().digest(), off.sim().trace().digest());
    let mut v2 = sim2();
    v2.set_builtin_selector(false);
    let (mut a2, mut b2) = (ExternalTest2::new(sim2()), ExternalTest2::new(v2));
    for k in 0..300u64 {
        let c = [(k % 8) as u8, ((k / 2) % 8) as u8];
        let a = Action2::switch(c).unwrap();
        a2.step(Some(a)).unwrap();
        b2.step(Some(a)).unwrap();
        // Skipped: the reported built-in decision repeats the applied states.
        assert_eq!(b2.observe().unwrap().builtin_switch, c.map(f64::from));
    }
    assert_eq!(a2.sim().trace().digest(), b2.sim().trace().digest());
}

#[test]
fn metrics_off_is_the_same_simulation_without_the_accumulators() {
    // Test 1 with windows inside the run, so that metrics on has something to accumulate.
    let cfg = "[scenario]\nwindow_pre_s = [0.01, 0.02]\nwindow_post_s = [0.03, 0.04]\n";
    let mk = |metrics: bool| {
        let mut s = Test1Sim::new(load_test1(cfg, &[]).unwrap()).unwrap();
        if !metrics {
            s.set_metrics_off();
        }
        ExternalTest1::new(s)
    };
    let (mut on, mut off) = (mk(true), mk(false));
    assert!(on.sim().metrics_enabled() && !off.sim().metrics_enabled());
    for k in 0..2_500 {
        on.step(Some(action(k))).unwrap();
        off.step(Some(action(k))).unwrap();
        assert_eq!(on.observe().unwrap().to_array(), off.observe().unwrap().to_array());
        assert_eq!(on.obs_sin_cos(), Real::sin_cos(on.observe().unwrap().theta_elec_rad));
    }
    assert_eq!(on.sim().trace().digest(), off.sim().trace().digest());
    assert_eq!(on.sim().plant_state(), off.sim().plant_state());
    let (m_on, m_off) = (on.sim().metrics(), off.sim().metrics());
    for (w_on, w_off) in [(m_on.windows.pre, m_off.windows.pre), (m_on.windows.post, m_off.windows.post)] {
        assert!(w_on.switching_frequency_hz > 0.0 && w_on.torque_mean_nm.is_finite(), "{w_on:?}");
        assert_eq!(w_off.switching_frequency_hz, 0.0, "nothing counted with the metrics off");
    }

    // Test 2: the same trace, no accumulated statistics.
    let mut v = sim2();
    v.set_metrics_off();
    let (mut a2, mut b2) = (ExternalTest2::new(sim2()), ExternalTest2::new(v));
    for k in 0..400u64 {
        let a = Action2::switch([(k % 8) as u8, ((k / 3) % 8) as u8]).unwrap();
        a2.step(Some(a)).unwrap();
        b2.step(Some(a)).unwrap();
    }
    assert_eq!(a2.sim().trace().digest(), b2.sim().trace().digest());
    assert_eq!(a2.sim().state(), b2.sim().state());
    assert!(!b2.sim().metrics_enabled());
    assert!(a2.sim().metrics().friction_utilisation_max > 0.0);
    assert_eq!(b2.sim().metrics().friction_utilisation_max, 0.0);
}

#[test]
fn env_metrics_setting_reaches_the_simulation() {
    let on = EnvSettings { metrics: true, ..EnvSettings::test1() };
    let e = Test1Env::new(load_test1("", &[]).unwrap(), None, on).unwrap();
    assert!(e.inner().sim().metrics_enabled());
    let mut e = Test1Env::new(load_test1("", &[]).unwrap(), None, EnvSettings::test1()).unwrap();
    e.reset(0).unwrap();
    assert!(!e.inner().sim().metrics_enabled(), "off by default");
    let mut v =
        Test2Env::new(load_config("", &[]).unwrap(), EnvSettings { metrics: true, ..EnvSettings::test2() })
            .unwrap();
    v.reset(0).unwrap();
    assert!(v.inner().sim().metrics_enabled());
}

/// The environments' plant step (one RK6 step per period) against Test 1's (four RK4 sub-steps)
/// under the same external switch states, both against RK4 with 64 sub-steps: RK6 × 1 is the
/// closer one, by far (the loop is open: the actions do not depend on the state).
#[test]
fn rk6_once_per_period_tracks_a_fine_plant_closer_than_rk4_four_times() {
    let mk = |method: &str, n_sub: u32| {
        let cfg = format!("[integrator]\nmethod = \"{method}\"\nn_sub = {n_sub}\n");
        let mut s = Test1Sim::new(load_test1(&cfg, &[]).unwrap()).unwrap();
        s.set_trace_off();
        ExternalTest1::new(s)
    };
    let (mut six, mut four, mut fine) = (mk("rk6", 1), mk("rk4", 4), mk("rk4", 64));
    let (mut e6, mut e4) = (0.0f64, 0.0f64);
    for k in 0..3_000u64 {
        let a = Action::switch([1, 3, 2, 6, 4, 5, 0][((k / 3 + k * k / 7) % 7) as usize]).unwrap();
        for x in [&mut six, &mut four, &mut fine] {
            x.step(Some(a)).unwrap();
        }
        let i = |x: &ExternalTest1| x.sim().current_dq(x.sim().plant_state().psi);
        let f = i(&fine);
        let err = |x: &ExternalTest1| (i(x).d - f.d).abs().max((i(x).q - f.q).abs());
        e6 = e6.max(err(&six));
        e4 = e4.max(err(&four));
    }
    println!("against RK4 x 64 over 3 000 periods: rk6 x 1 {e6:.2e} A, rk4 x 4 {e4:.2e} A");
    assert!(e6 < 1e-9 && e6 * 10.0 < e4, "rk6 x 1 {e6:e} A, rk4 x 4 {e4:e} A");
}
