//! The controllers in f32 (`control.precision = "f32"`, the firmware's scalar) against the f64
//! engine, and the processor-in-the-loop runs against the host f32 runs: Test 1's drive, Test 2's
//! two master–slave pair drives.
//!
//! Tolerances: spec motor-control Decisions, "Plant integration" (window speed means within
//! 0.03 rad/s, torque and flux means within 0.2 %, torque-ripple σ within 8 %, switching
//! frequency within 3 %). The f64 side is `tests/golden/*.metrics.json`, which
//! `digests::*` pins bit for bit against the f64 engine.

use evtraction::EngineError;
use evtraction::config::{ControllerKind, Precision, SpeedSource, Test1Config};
use evtraction::integrator::IntegratorConfig;
use evtraction::pil::{self, PilOptions};
use evtraction::test1;
use evtraction::test2::{self, Test2Config, Variant};
use serde_json::Value;
use std::time::Duration;

type Run = (test2::Test2Metrics, evtraction::trace::Trace);

fn golden(name: &str) -> Value {
    let path = format!("{}/golden/{name}.metrics.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect("golden file")).expect("golden parses")
}

/// Every breach of the tolerances between the f64 (`want`) and f32 (`got`) window metrics.
fn breaches(got: &Value, want: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for w in ["pre", "post"] {
        let g = |k: &str| got["windows"][w][k].as_f64().expect("metric");
        let f = |k: &str| want["windows"][w][k].as_f64().expect("metric");
        let rel = |k: &str| ((g(k) - f(k)) / f(k)).abs();
        let checks = [
            ("speed_mean_rad_s", (g("speed_mean_rad_s") - f("speed_mean_rad_s")).abs(), 0.03),
            ("torque_mean_nm", rel("torque_mean_nm"), 0.002),
            ("flux_mean_wb", rel("flux_mean_wb"), 0.002),
            ("torque_ripple_std_pct", rel("torque_ripple_std_pct"), 0.08),
            ("switching_frequency_hz", rel("switching_frequency_hz"), 0.03),
        ];
        for (k, d, tol) in checks {
            eprintln!("{w:4} {k:24} f64 {:>14.6} f32 {:>14.6} diff {d:.3e} (tol {tol})", f(k), g(k));
            if d.is_nan() || d > tol {
                out.push(format!("{w}.{k}: {d:.3e} > {tol}"));
            }
        }
    }
    out
}

fn test1_run(
    controller: ControllerKind,
    source: SpeedSource,
    p: Precision,
    scheme: IntegratorConfig,
) -> Value {
    let mut c = Test1Config::default();
    c.control.controller = controller;
    c.control.speed_source = source;
    c.control.precision = p;
    c.integrator = scheme;
    let (m, _) = test1::run(c).expect("Test 1 run");
    serde_json::to_value(&m).expect("metrics serialise")
}

/// The full 1 s run in f32 under the `reference` integrator, against the golden metrics (the f64
/// run under the same integrator): only the controller's scalar differs.
fn f32_run(controller: ControllerKind, source: SpeedSource) -> Value {
    test1_run(controller, source, Precision::F32, IntegratorConfig::reference())
}

#[test]
fn f32_paper_configuration_within_plant_integration_tolerances() {
    let got = f32_run(ControllerKind::Dtnc, SpeedSource::Mras);
    let want = golden("test1_paper");
    assert_ne!(got["trace_sha256"], want["trace_sha256"], "the f32 run must differ from the f64 one");
    let b = breaches(&got, &want);
    assert!(b.is_empty(), "{b:?}");
}

#[test]
fn f32_dtc_encoder_within_plant_integration_tolerances() {
    let got = f32_run(ControllerKind::Dtc, SpeedSource::Encoder);
    let want = golden("test1_dtc_encoder");
    let b = breaches(&got, &want);
    assert!(b.is_empty(), "{b:?}");
    // Equal switching through the pre window gives an equal f64 plant trajectory there.
    assert_eq!(got["windows"]["pre"], want["windows"]["pre"]);
}

/// The same comparison under the default `fast` integrator, f32 against the f64 run of the same
/// config (run with `--ignored --nocapture`; the figures are in docs/EMBEDDED.md).
#[test]
#[ignore = "4 full Test 1 runs; figures in docs/EMBEDDED.md"]
fn f32_test1_fast_scheme_against_f64() {
    let mut bad = Vec::new();
    for (c, s) in [(ControllerKind::Dtnc, SpeedSource::Mras), (ControllerKind::Dtc, SpeedSource::Encoder)] {
        eprintln!("{c:?} + {s:?}, fast:");
        let fast = IntegratorConfig::default();
        let (got, want) = (test1_run(c, s, Precision::F32, fast), test1_run(c, s, Precision::F64, fast));
        bad.extend(breaches(&got, &want));
    }
    assert!(bad.is_empty(), "{bad:?}");
}

/// External switch actions reach the host f32 controller (`Test1Sim::actuate`): the table's
/// zero-vector memory holds the applied action, as the f64 controller's does, and f32 and f64
/// under the same actions stay within the plant-integration tolerances.
#[test]
fn f32_test1_external_switch_actions_reach_the_controller() {
    use evtraction::external::{Action, ExternalTest1};
    use pmsm::SwitchState;
    struct Seen {
        /// The built-in decision right after each burst of actions.
        after_burst: Vec<u8>,
        /// (Ω [rad/s], T_e [N·m]) over the 20 ms after the last burst.
        tail: Vec<(f64, f64)>,
    }
    let run = |p: Precision| {
        let mut c = Test1Config::default();
        (c.control.controller, c.control.speed_source, c.control.precision) =
            (ControllerKind::Dtc, SpeedSource::Encoder, p);
        c.scenario.t_end_s = 0.06;
        (c.scenario.window_pre_s, c.scenario.window_post_s) = ([0.02, 0.03], [0.04, 0.06]);
        let mut x = ExternalTest1::new(test1::Test1Sim::new(c).unwrap());
        let mut seen = Seen { after_burst: Vec::new(), tail: Vec::new() };
        // At rest with Ω* = 0 the table's decision is a zero vector, V0 or V7 whichever is
        // nearer the last applied state: V7 (zero voltage, the plant stays at rest) → V7.
        x.set_speed_ref(Some(0.0));
        for _ in 0..10 {
            let o = x.step(Some(Action::Switch(SwitchState::V7))).unwrap();
            assert_eq!(o.applied_switch, 7.0);
        }
        seen.after_burst.push(x.observe().unwrap().builtin_switch as u8);
        x.set_speed_ref(None);
        // Running: bursts of active vectors in place of the decisions, the drive in between.
        for burst in 0..4u8 {
            for _ in 0..400 {
                x.step(None).unwrap();
            }
            for j in 0..5u8 {
                let s = SwitchState(1 + (burst + j) % 6);
                let o = x.step(Some(Action::Switch(s))).unwrap();
                assert_eq!(o.applied_switch, f64::from(s.0));
            }
            seen.after_burst.push(x.observe().unwrap().builtin_switch as u8);
        }
        while x.sim().step_index() < x.sim().steps_total() {
            let o = *x.observe().unwrap();
            if o.t_s >= 0.04 {
                seen.tail.push((o.speed_mech_rad_s, o.torque_nm));
            }
            x.act(None).unwrap();
        }
        seen
    };
    let (a, b) = (run(Precision::F32), run(Precision::F64));
    assert_eq!(a.after_burst[0], 7, "f32 zero vector after V7 actions");
    assert_eq!(a.after_burst, b.after_burst, "built-in decisions after the actions, f32 vs f64");
    let mean = |v: &[(f64, f64)], f: fn(&(f64, f64)) -> f64| v.iter().map(f).sum::<f64>() / v.len() as f64;
    let (w32, w64) = (mean(&a.tail, |r| r.0), mean(&b.tail, |r| r.0));
    let (t32, t64) = (mean(&a.tail, |r| r.1), mean(&b.tail, |r| r.1));
    eprintln!("tail: speed {w32} / {w64} rad/s, torque {t32} / {t64} N·m");
    assert!((w32 - w64).abs() <= 0.03, "speed mean {w32} vs {w64}");
    assert!(((t32 - t64) / t64).abs() <= 0.002, "torque mean {t32} vs {t64}");
    // Duty cycles need the f64 controller; a link without an override (the PIL target's) refuses
    // switch actions too. Both errors name the field.
    let mut c = Test1Config::default();
    c.control.precision = Precision::F32;
    let mut x = ExternalTest1::new(test1::Test1Sim::new(c.clone()).unwrap());
    let e = x.step(Some(Action::duties([0.5; 3]).unwrap())).unwrap_err();
    assert_eq!(e.field(), Some("control.precision"), "{e}");
    struct NoOverride(evtraction::precision::HostF32);
    impl evtraction::precision::ControlLink for NoOverride {
        fn step(&mut self, s: &dtc::link::Sample) -> evtraction::Result<dtc::link::Decision> {
            self.0.step(s)
        }
        fn name(&self) -> &'static str {
            "qemu"
        }
    }
    let link = NoOverride(evtraction::precision::HostF32::new(&c, None).unwrap());
    let sim = test1::Test1Sim::with_link(c, None, Some(Box::new(link))).unwrap();
    let mut x = ExternalTest1::new(sim);
    x.step(None).unwrap();
    let e = x.step(Some(Action::Switch(SwitchState::V7))).unwrap_err();
    assert_eq!(e.field(), Some("control.precision"), "{e}");
    assert!(e.to_string().contains("`qemu` controller takes no external actions"), "{e}");
}

/// The 0.05 s Test 1 of the CI step: windows inside the run.
fn short_overrides() -> Vec<(String, toml::Value)> {
    ["scenario.t_end_s=0.05", "scenario.window_pre_s=[0.02, 0.03]", "scenario.window_post_s=[0.04, 0.05]"]
        .iter()
        .chain(&["scenario.load_step_s=0.035"])
        .map(|s| evtraction::config::parse_override(s).expect("override"))
        .collect()
}

/// Runs when the emulator and the image are there (CI builds both; `scripts/test.sh` checks the
/// same equality from the command line and fails if it cannot).
#[test]
fn pil_digest_equals_host_f32_digest() {
    let opts = PilOptions::default();
    let have_qemu = std::process::Command::new(&opts.qemu).arg("--version").output().is_ok();
    if !have_qemu || !opts.image.is_file() {
        eprintln!("SKIPPED: qemu-system-arm or {} missing", opts.image.display());
        return;
    }
    // The plant's integration is the host's: the target runs under any `control.n_sub`.
    let plant = ["integrator.scheme=\"reference\"", "control.n_sub=8"];
    let mut digests = Vec::new();
    for (controller, extra) in [("dtnc", &[][..]), ("dtc", &[][..]), ("dtc", &plant[..])] {
        let mut ov = short_overrides();
        ov.push(evtraction::config::parse_override(&format!("control.controller=\"{controller}\"")).unwrap());
        ov.extend(extra.iter().map(|s| evtraction::config::parse_override(s).unwrap()));
        let (run, stats) = pil::run_test1("", &ov, &opts).expect("PIL run");
        ov.push(evtraction::config::parse_override("control.precision=\"f32\"").unwrap());
        let host = evtraction::scenario::run("test1", "", &ov).expect("host f32 run");
        assert_eq!(run.digest, host.digest, "{controller} {extra:?}: PIL vs host f32");
        assert_eq!(stats.raw.steps, 2500);
        eprintln!("{controller} {extra:?}: {stats}");
        digests.push(run.digest);
    }
    assert_ne!(digests[1], digests[2], "the plant's sub-steps change the trace");
}

#[test]
fn pil_failures_are_typed_errors() {
    let ov = short_overrides();
    let missing = PilOptions { qemu: "/nonexistent/qemu-system-arm".into(), ..PilOptions::default() };
    let image = std::env::temp_dir().join("evtraction-pil-test.elf");
    std::fs::write(&image, b"not an image").unwrap();
    let e =
        pil::run_test1("", &ov, &PilOptions { image: image.clone(), ..missing }).err().expect("a PIL error");
    assert!(matches!(e, EngineError::Pil { stage: "starting the target", .. }), "{e}");
    assert!(e.to_string().contains("not found"), "{e}");
    let no_image = PilOptions { image: "/nonexistent/fw.elf".into(), ..PilOptions::default() };
    let e = pil::run_test1("", &ov, &no_image).err().expect("a PIL error");
    assert!(matches!(e, EngineError::Pil { .. }) && e.to_string().contains("fw.elf"), "{e}");
    // A target that never answers: the boot read times out.
    let silent = std::env::temp_dir().join("evtraction-silent-target.sh");
    std::fs::write(&silent, "#!/bin/sh\nexec sleep 30\n").unwrap();
    std::process::Command::new("chmod").arg("+x").arg(&silent).status().unwrap();
    let opts =
        PilOptions { qemu: silent, image, boot_timeout: Duration::from_millis(300), ..PilOptions::default() };
    let t0 = std::time::Instant::now();
    let e = pil::run_test1("", &ov, &opts).err().expect("a PIL error");
    assert!(matches!(e, EngineError::Pil { stage: "booting the image", .. }), "{e}");
    assert!(e.to_string().contains("no reply"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(5));
    // A config the firmware does not run is refused before starting anything.
    let mut ov = short_overrides();
    ov.push(evtraction::config::parse_override("control.torque_band_nm=0.25").unwrap());
    let e = pil::run_test1("", &ov, &PilOptions::default()).err().expect("a PIL error");
    assert_eq!(e.field(), Some("control"), "{e}");
}

#[test]
fn precision_f32_is_refused_where_unsupported() {
    let f32_ov = evtraction::config::parse_override("control.precision=\"f32\"").unwrap();
    // The open-loop run has no controller: the key is named.
    let e = evtraction::scenario::run("open-loop", "", std::slice::from_ref(&f32_ov)).err().expect("refused");
    assert_eq!(e.field(), Some("control.precision"), "{e}");
    assert!(e.to_string().contains("no controller"), "{e}");
    let e = evtraction::scenario::find("open-loop")
        .unwrap()
        .effective_config("[control]\nprecision = \"f32\"\n", &[])
        .expect_err("refused");
    assert_eq!(e.field(), Some("control.precision"), "{e}");
    let mut c = Test1Config::default();
    c.control.precision = Precision::F32;
    c.control.controller = ControllerKind::AnnPwm;
    assert_eq!(c.validate().unwrap_err().field(), Some("control.precision"));
}

// ---- Test 2: the two master–slave pair drives in f32 -------------------------------------------

/// A short Test 2 (CI): `t_end` [s] with the straight window over its last two thirds and the
/// turn windows inside it (the run never steers; only the straight metrics are compared).
fn test2_short(variant: Variant, source: SpeedSource, scheme: IntegratorConfig, t_end: f64) -> Test2Config {
    let mut c = Test2Config::preset(variant);
    c.control.speed_source = source;
    c.integrator = scheme;
    c.scenario.t_end_s = t_end;
    let t0 = t_end / 3.0;
    c.scenario.straight_window_s = [t0, t_end];
    c.scenario.turn_windows_s = [[t0, 2.0 * t0], [2.0 * t0, t_end]];
    c
}

fn with_precision(mut c: Test2Config, p: Precision) -> Test2Config {
    c.control.precision = p;
    c
}

/// The straight-window metrics of vehicle Decision 11 that a short run has: speed mean (1e-3
/// relative) and the four motors' torque means (1 %), f32 against f64, each bound by
/// max(tolerance, 2 × the f64 run's own move under the spec's probe R_s × (1 ± 2e-6)).
fn short_breaches(name: &str, base: Test2Config) -> Vec<String> {
    let run = |c: Test2Config| {
        let (m, _) = test2::run(c).expect("short Test 2 runs");
        let s = m.straight.expect("straight window inside the run");
        (m, s)
    };
    let (m64, s64) = run(with_precision(base, Precision::F64));
    let (m32, s32) = run(with_precision(base, Precision::F32));
    assert_ne!(m32.trace_sha256, m64.trace_sha256, "{name}: the f32 run must differ from the f64 one");
    assert!(m32.energy_balance_residual_rel < 1e-6, "{name}: {}", m32.energy_balance_residual_rel);
    let probe = |k: f64| {
        let mut c = base;
        c.motor.rs_ohm *= 1.0 + k;
        run(c).1
    };
    let (p, q) = (probe(2e-6), probe(-2e-6));
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    let mut rows = vec![(
        "speed mean",
        s32.speed_mean_mps,
        s64.speed_mean_mps,
        p.speed_mean_mps,
        q.speed_mean_mps,
        1e-3_f64,
    )];
    for i in 0..4 {
        let (a, b, c, d) =
            (s32.torque_mean_nm[i], s64.torque_mean_nm[i], p.torque_mean_nm[i], q.torque_mean_nm[i]);
        rows.push((
            ["M1 torque mean", "M2 torque mean", "M3 torque mean", "M4 torque mean"][i],
            a,
            b,
            c,
            d,
            0.01,
        ));
    }
    let mut bad = Vec::new();
    for (what, f32v, f64v, pv, qv, tol) in rows {
        let bound = tol.max(2.0 * rel(pv, f64v).max(rel(qv, f64v)));
        let d = rel(f32v, f64v);
        eprintln!("{name} {what:16} f64 {f64v:>12.6} f32 {f32v:>12.6} rel {d:.2e} (bound {bound:.1e})");
        if d.is_nan() || d > bound {
            bad.push(format!("{name} {what}: {d:e} > {bound:e}"));
        }
    }
    bad
}

/// Host f32 Test 2 against f64, short runs: both variants, both speed sources, both integrator
/// schemes (the full-run table is in docs/EMBEDDED.md, `f32_test2_full_runs_against_f64`).
#[test]
fn f32_test2_short_runs_within_vehicle_tolerances_of_f64() {
    let mut bad = Vec::new();
    for (name, v, src, scheme) in [
        ("paper mras fast", Variant::Paper, SpeedSource::Mras, IntegratorConfig::test2_default()),
        ("hs mras fast", Variant::Hs, SpeedSource::Mras, IntegratorConfig::test2_default()),
        ("hs encoder fast", Variant::Hs, SpeedSource::Encoder, IntegratorConfig::test2_default()),
        ("paper encoder reference", Variant::Paper, SpeedSource::Encoder, IntegratorConfig::reference()),
    ] {
        bad.extend(short_breaches(name, test2_short(v, src, scheme, 0.3)));
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The f32 controllers are part of the snapshot: a clone continues bit for bit, and external
/// actions reach them.
#[test]
fn f32_test2_snapshot_and_external_actions() {
    let cfg = with_precision(
        test2_short(Variant::Hs, SpeedSource::Mras, IntegratorConfig::test2_default(), 0.01),
        Precision::F32,
    );
    let mut a = test2::Test2Sim::new(cfg).unwrap();
    assert!(a.drive(0).is_none(), "no f64 drive in an f32 run");
    for _ in 0..200 {
        a.step().unwrap();
    }
    let mut b = a.clone();
    let (ma, _) = {
        evtraction::stepper::Stepper::run_to_end(&mut a).unwrap();
        a.finish()
    };
    let (mb, _) = {
        evtraction::stepper::Stepper::run_to_end(&mut b).unwrap();
        b.finish()
    };
    assert_eq!(ma.trace_sha256, mb.trace_sha256);
    // Zero vectors for 1 ms instead of the drives' decisions: the torques fall below the built-in
    // run's (braking, −15.7 N·m at 20 m/s), which keeps ≈ 19.5 N·m.
    let torque_after = |action: Option<[pmsm::SwitchState; 2]>| {
        let mut x = evtraction::external::ExternalTest2::new(test2::Test2Sim::new(cfg).unwrap());
        for _ in 0..50 {
            x.step(action.map(evtraction::external::Action2::Switch)).unwrap();
        }
        x.observe().unwrap().torque_nm
    };
    let (held, builtin) = (torque_after(Some([pmsm::SwitchState::V0; 2])), torque_after(None));
    assert!(held.iter().zip(&builtin).all(|(h, b)| *h < 0.0 && *b > 10.0), "{held:?} {builtin:?}");
    // Duty cycles need the f64 drives: the f32 controllers refuse them, naming the field.
    let mut x = evtraction::external::ExternalTest2::new(test2::Test2Sim::new(cfg).unwrap());
    let e = x.step(Some(evtraction::external::Action2::Duties([[0.5; 3]; 2]))).unwrap_err();
    assert!(e.to_string().contains("control.precision"), "{e}");
}

/// Full 24 s runs, f32 against f64, with vehicle Decision 11's table (run with `--ignored
/// --nocapture`; the figures are in docs/EMBEDDED.md): each bound is max(tolerance, 2 × the f64
/// run's own move under the probe R_s × (1 ± 2e-6)), as `integrator::test2_agrees` compares.
#[test]
#[ignore = "8 full Test 2 runs per case; figures in docs/EMBEDDED.md"]
fn f32_test2_full_runs_against_f64() {
    let mut bad = Vec::new();
    for (name, v, src, reference) in [
        ("paper mras", Variant::Paper, SpeedSource::Mras, crate::test2::paper as fn() -> &'static Run),
        ("paper encoder", Variant::Paper, SpeedSource::Encoder, crate::test2::paper_encoder),
        ("hs mras", Variant::Hs, SpeedSource::Mras, crate::test2::hs),
        ("hs encoder", Variant::Hs, SpeedSource::Encoder, crate::test2::hs_encoder),
    ] {
        let mut cfg = Test2Config::preset(v);
        cfg.control.speed_source = src;
        let (m32, _) = test2::run(with_precision(cfg, Precision::F32)).unwrap();
        let r = &reference().0;
        let probe = |k: f64| {
            let mut c = cfg;
            c.motor.rs_ohm *= 1.0 + k;
            crate::integrator::test2_table(&test2::run(c).unwrap().0)
        };
        let (tf, tr) = (crate::integrator::test2_table(&m32), crate::integrator::test2_table(r));
        let (tp, tm) = (probe(2e-6), probe(-2e-6));
        for (((f, r), p), q) in tf.iter().zip(&tr).zip(&tp).zip(&tm) {
            let d = |x: f64| if f.3 { ((x - r.1) / r.1).abs() } else { (x - r.1).abs() };
            let spread = d(p.1).max(d(q.1));
            let bound = f.2.max(2.0 * spread);
            println!(
                "{name:14} {:32} f32 {:.2e}  probes {:.2e}  tolerance {:.1e}  bound {bound:.1e}{}",
                f.0,
                d(f.1),
                spread,
                f.2,
                if d(f.1) > bound { "  BREACH" } else { "" }
            );
            if d(f.1) > bound {
                bad.push(format!("{name} {}: {:e} > {bound:e}", f.0, d(f.1)));
            }
        }
        println!(
            "{name:14} master switches f32 {:?} f64 {:?}; energy residual f32 {:.1e}",
            m32.inverters.iter().map(|i| i.master_switches).collect::<Vec<_>>(),
            r.inverters.iter().map(|i| i.master_switches).collect::<Vec<_>>(),
            m32.energy_balance_residual_rel
        );
        assert!(m32.energy_balance_residual_rel < 1e-6);
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The 0.02 s Test 2 of the CI step (1 000 periods, two exchanges each): the straight and turn
/// windows inside the run.
fn test2_pil_overrides(variant: &str, source: &str) -> Vec<(String, toml::Value)> {
    [
        format!("scenario.variant=\"{variant}\""),
        format!("control.speed_source=\"{source}\""),
        "scenario.t_end_s=0.02".to_string(),
        "scenario.straight_window_s=[0.01, 0.02]".to_string(),
        "scenario.turn_windows_s=[[0.01, 0.015], [0.015, 0.02]]".to_string(),
    ]
    .iter()
    .map(|s| evtraction::config::parse_override(s).expect("override"))
    .collect()
}

/// Both pair drives on the target: the digest equals the host f32 run's (runs when the emulator
/// and the image are there, as `pil_digest_equals_host_f32_digest`).
#[test]
fn pil_test2_digest_equals_host_f32_digest() {
    let opts = PilOptions::default();
    let have_qemu = std::process::Command::new(&opts.qemu).arg("--version").output().is_ok();
    if !have_qemu || !opts.image.is_file() {
        eprintln!("SKIPPED: qemu-system-arm or {} missing", opts.image.display());
        return;
    }
    // Test 2 from rest, sensorless; scripts/pil.sh runs Test 2-HS with the encoder (flying start).
    let mut ov = test2_pil_overrides("paper", "mras");
    let (run, stats) = pil::run_test2("", &ov, &opts).expect("PIL Test 2 run");
    ov.push(evtraction::config::parse_override("control.precision=\"f32\"").unwrap());
    let host = evtraction::scenario::run("test2", "", &ov).expect("host f32 run");
    assert_eq!(run.digest, host.digest, "paper mras: PIL vs host f32");
    assert_eq!(stats.raw.steps, 2 * 1000, "one pair step per inverter and period");
    eprintln!("test2 paper mras: {stats}");
}

#[test]
fn pil_test2_failures_are_typed_errors() {
    let ov = test2_pil_overrides("paper", "mras");
    let missing = PilOptions { qemu: "/nonexistent/qemu-system-arm".into(), ..PilOptions::default() };
    let image = std::env::temp_dir().join("evtraction-pil-test2.elf");
    std::fs::write(&image, b"not an image").unwrap();
    let e =
        pil::run_test2("", &ov, &PilOptions { image: image.clone(), ..missing }).err().expect("a PIL error");
    assert!(matches!(e, EngineError::Pil { stage: "starting the target", .. }), "{e}");
    // A target that never answers the first PairInit: the boot read times out, no hang.
    let silent = std::env::temp_dir().join("evtraction-silent-target2.sh");
    std::fs::write(&silent, "#!/bin/sh\nexec sleep 30\n").unwrap();
    std::process::Command::new("chmod").arg("+x").arg(&silent).status().unwrap();
    let opts =
        PilOptions { qemu: silent, image, boot_timeout: Duration::from_millis(300), ..PilOptions::default() };
    let t0 = std::time::Instant::now();
    let e = pil::run_test2("", &ov, &opts).err().expect("a PIL error");
    assert!(matches!(e, EngineError::Pil { stage: "booting the image", .. }), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(5));
    // A pair drive the firmware does not run is refused before starting anything.
    let mut ov = test2_pil_overrides("paper", "mras");
    ov.push(evtraction::config::parse_override("scenario.master_dwell_s=0.002").unwrap());
    let e = pil::run_test2("", &ov, &PilOptions::default()).err().expect("a config error");
    assert_eq!(e.field(), Some("scenario.master_dwell_s"), "{e}");
}
