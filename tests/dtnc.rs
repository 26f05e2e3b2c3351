//! DTNC: committed networks, data-set reproducibility, training determinism, closed-loop Test 1.

use evtraction::config::{ControllerKind, DtncModel, SpeedSource, Test1Config};
use evtraction::dataset::{DatasetSpec, generate};
use evtraction::{models, test1, training};

fn doc(json: &str) -> serde_json::Value {
    serde_json::from_str(json).unwrap()
}

#[test]
fn committed_networks_load_and_record_their_training() {
    for (json, inputs) in [(models::RAW_JSON, 3), (models::SINCOS_JSON, 4)] {
        let net = models::parse(json).unwrap();
        let d = doc(json);
        assert_eq!(d["topology"]["inputs"], inputs);
        assert_eq!(d["training"]["method"], "levenberg_marquardt");
        let _ = net;
    }
}

#[test]
fn dataset_is_reproducible_and_matches_the_committed_digest() {
    let spec = DatasetSpec::default();
    // The committed network was trained on the data of the `reference` integrator.
    let base = Test1Config {
        integrator: evtraction::integrator::IntegratorConfig::reference(),
        ..Default::default()
    };
    let a = generate(&base, &spec).unwrap();
    assert!(a.inputs.len() > 10_000 && a.inputs.len() <= 36 * 2000);
    assert!(a.labels.iter().all(|l| l.iter().all(|v| *v == 0.0 || *v == 1.0)));
    let recorded = doc(models::RAW_JSON)["training"]["data_digest"].as_str().unwrap().to_string();
    assert_eq!(
        a.digest, recorded,
        "the data set no longer reproduces the one the committed net was trained on"
    );
}

#[test]
fn small_training_is_bit_reproducible() {
    let spec = DatasetSpec { max_per_cell: 40, t_end_s: 0.35, load_step_s: 0.25, ..DatasetSpec::default() };
    let base = Test1Config::default();
    let ds = generate(&base, &spec).unwrap();
    let mut settings = training::default_settings(&base);
    settings.epochs = 4;
    let a = training::train_on(&ds, DtncModel::SinCos, &settings, &mut |_| {}).unwrap();
    let b = training::train_on(&ds, DtncModel::SinCos, &settings, &mut |_| {}).unwrap();
    assert_eq!(a.json, b.json);
    assert_eq!(a.report.content_hash, b.report.content_hash);
    assert!(a.report.train_mse.last().unwrap() < a.report.train_mse.first().unwrap());
}

fn check_holds(cfg: Test1Config) {
    let (m, _) = test1::run(cfg.clone()).unwrap();
    for w in [m.windows.pre, m.windows.post] {
        assert!(
            (w.speed_mean_rad_s - 400.0).abs() <= 2.0,
            "{:?}: {}",
            cfg.control.controller,
            w.speed_mean_rad_s
        );
    }
}

#[test]
fn test1_with_dtnc_holds_speed_encoder_and_mras() {
    for model in [DtncModel::Raw, DtncModel::SinCos] {
        for source in [SpeedSource::Encoder, SpeedSource::Mras] {
            let mut cfg = Test1Config::default();
            cfg.control.controller = ControllerKind::Dtnc;
            cfg.control.dtnc_model = model;
            cfg.control.speed_source = source;
            check_holds(cfg);
        }
    }
}

#[test]
fn test1_with_ann_pwm_runs_and_holds_speed() {
    let mut cfg = Test1Config::default();
    cfg.control.controller = ControllerKind::AnnPwm;
    check_holds(cfg);
}

/// Full retraining reproduces the committed weights byte for byte (minutes in release:
/// `cargo test --release -p evtraction-tests -- --ignored retrain`).
#[test]
#[ignore]
fn retrain_reproduces_committed_weights() {
    for (which, json) in [(DtncModel::Raw, models::RAW_JSON), (DtncModel::SinCos, models::SINCOS_JSON)] {
        let d = doc(json);
        let settings: nn::LmSettings = serde_json::from_value(d["training"]["settings"].clone()).unwrap();
        let t =
            training::train(&Test1Config::default(), &DatasetSpec::default(), which, &settings, &mut |_| {})
                .unwrap();
        assert_eq!(t.json.trim(), json.trim());
    }
}
