//! The controllers in f32 (`control.precision = "f32"`, the firmware's scalar) against the f64
//! engine, and the processor-in-the-loop run against the host f32 run.
//!
//! Tolerances: spec motor-control Decisions, "Plant integration" (window speed means within
//! 0.03 rad/s, torque and flux means within 0.2 %, torque-ripple σ within 8 %, switching
//! frequency within 3 %). The f64 side is `tests/golden/*.metrics.json`, which
//! `digests::*` pins bit for bit against the f64 engine.

use evtraction::EngineError;
use evtraction::config::{ControllerKind, Precision, SpeedSource, Test1Config};
use evtraction::pil::{self, PilOptions};
use evtraction::test1;
use serde_json::Value;
use std::time::Duration;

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

fn f32_run(controller: ControllerKind, source: SpeedSource) -> Value {
    let mut c = Test1Config::default();
    c.control.controller = controller;
    c.control.speed_source = source;
    c.control.precision = Precision::F32;
    let (m, _) = test1::run(c).expect("f32 run");
    serde_json::to_value(&m).expect("metrics serialise")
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
    let b = breaches(&got, &golden("test1_dtc_encoder"));
    assert!(b.is_empty(), "{b:?}");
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
    for controller in ["dtnc", "dtc"] {
        let mut ov = short_overrides();
        ov.push(evtraction::config::parse_override(&format!("control.controller=\"{controller}\"")).unwrap());
        let (run, stats) = pil::run_test1("", &ov, &opts).expect("PIL run");
        ov.push(evtraction::config::parse_override("control.precision=\"f32\"").unwrap());
        let host = evtraction::scenario::run("test1", "", &ov).expect("host f32 run");
        assert_eq!(run.digest, host.digest, "{controller}: PIL vs host f32");
        assert_eq!(stats.raw.steps, 2500);
        eprintln!("{controller}: {stats}");
    }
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
    let ov = vec![evtraction::config::parse_override("control.precision=\"f32\"").unwrap()];
    let e = evtraction::scenario::run("test2", "", &ov).err().expect("test2 refuses f32");
    assert_eq!(e.field(), Some("control.precision"), "{e}");
    let mut c = Test1Config::default();
    c.control.precision = Precision::F32;
    c.control.controller = ControllerKind::AnnPwm;
    assert_eq!(c.validate().unwrap_err().field(), Some("control.precision"));
}
