//! DTNC training (spec motor-control §7.1): data set → encoding → Levenberg–Marquardt → weights
//! document with metadata.

use crate::config::{DtncModel, Test1Config};
use crate::dataset::{self, Dataset, DatasetSpec};
use crate::error::{EngineError, Result};
use dtc::dtnc::DtncNet;
use nn::{AnyMlp, EpochReport, InputScaling, LmSettings, Mlp, TrainReport, TrainingMeta};
use serde::Serialize;

/// Training outcome.
pub struct Trained {
    /// The network.
    pub net: AnyMlp<f64>,
    /// The weights document (JSON text, with metadata and content hash).
    pub json: String,
    /// Report.
    pub report: TrainingReport,
}

/// What `train-dtnc` writes next to the weights.
#[derive(Clone, Debug, Serialize)]
pub struct TrainingReport {
    /// `raw` or `sin_cos`.
    pub encoding: DtncModel,
    /// sha256 of the data set.
    pub data_digest: String,
    /// Samples logged / kept after balancing / train / validation.
    pub samples_raw: usize,
    /// Kept after balancing.
    pub samples_balanced: usize,
    /// Training split size.
    pub samples_train: usize,
    /// Validation split size (every 7th sample).
    pub samples_validation: usize,
    /// Epochs run.
    pub epochs: u32,
    /// Epoch whose weights were kept (best validation MSE).
    pub best_epoch: u32,
    /// Why training stopped.
    pub stop: String,
    /// Training MSE per epoch.
    pub train_mse: Vec<f64>,
    /// Validation MSE per epoch.
    pub validation_mse: Vec<Option<f64>>,
    /// Final μ.
    pub final_mu: f64,
    /// Bit accuracy vs the table labels on the validation split.
    pub validation_bit_accuracy: f64,
    /// Switch-state (all three legs right) accuracy on the validation split.
    pub validation_state_accuracy: f64,
    /// Switch-state accuracy on validation samples with |θ_s| > 150° (near the ±π jump).
    pub validation_state_accuracy_near_pi: f64,
    /// Content hash of the weights.
    pub content_hash: String,
    /// The Levenberg–Marquardt settings used.
    pub settings: LmSettings,
}

/// A fitted network, its report, and the validation split (raw inputs, labels).
type Fit<const NI: usize> = (Mlp<f64, NI>, TrainReport, Vec<[f64; 3]>, Vec<[f64; 3]>);

fn fit<const NI: usize>(
    ds: &Dataset,
    settings: &LmSettings,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Fit<NI>> {
    let x: Vec<[f64; NI]> = dtc::dtnc::encode_all(&settings.scaling, &ds.inputs);
    let (tx, ty, vx, vy) = nn::train::split_every_nth(&x, &ds.labels, 7);
    // Raw (unencoded) validation inputs, for the near-±π accuracy.
    let raw_val: Vec<[f64; 3]> =
        ds.inputs.iter().enumerate().filter(|(i, _)| i % 7 == 6).map(|(_, v)| *v).collect();
    let (net, report) = nn::train_lm::<NI>(&tx, &ty, &vx, &vy, settings, progress)
        .map_err(|e| EngineError::Training { message: e.to_string() })?;
    Ok((net, report, raw_val, vy))
}

/// Generates the data set from `base`'s machine and bands and trains one network.
pub fn train(
    base: &Test1Config,
    spec: &DatasetSpec,
    encoding: DtncModel,
    settings: &LmSettings,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Trained> {
    let ds = dataset::generate(base, spec)?;
    train_on(&ds, encoding, settings, progress)
}

/// Trains one network on a given data set.
pub fn train_on(
    ds: &Dataset,
    encoding: DtncModel,
    settings: &LmSettings,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Trained> {
    let (net, report, raw_val, vy): (AnyMlp<f64>, TrainReport, _, _) = match encoding {
        DtncModel::Raw => {
            let (n, r, rv, vy) = fit::<3>(ds, settings, progress)?;
            (n.into(), r, rv, vy)
        }
        DtncModel::SinCos => {
            let (n, r, rv, vy) = fit::<4>(ds, settings, progress)?;
            (n.into(), r, rv, vy)
        }
    };
    let (mut bits, mut states, mut near, mut near_ok) = (0usize, 0usize, 0usize, 0usize);
    for (x, y) in raw_val.iter().zip(&vy) {
        let s = net.decide(x[0], x[1], x[2]);
        let got = [s.a() as u8 as f64, s.b() as u8 as f64, s.c() as u8 as f64];
        let b = got.iter().zip(y).filter(|(g, w)| g == w).count();
        bits += b;
        states += (b == 3) as usize;
        if x[2].abs() > 150f64.to_radians() {
            near += 1;
            near_ok += (b == 3) as usize;
        }
    }
    let n_val = raw_val.len().max(1);
    let summary = report.summary();
    let meta = TrainingMeta::levenberg_marquardt(&ds.digest, settings, summary);
    let json = match &net {
        AnyMlp::Raw(n) => n.to_json(Some(meta)),
        AnyMlp::SinCos(n) => n.to_json(Some(meta)),
    };
    let hash = match &net {
        AnyMlp::Raw(n) => n.content_hash_hex(),
        AnyMlp::SinCos(n) => n.content_hash_hex(),
    };
    let rep = TrainingReport {
        encoding,
        data_digest: ds.digest.clone(),
        samples_raw: ds.raw_samples,
        samples_balanced: ds.inputs.len(),
        samples_train: ds.inputs.len() - raw_val.len(),
        samples_validation: raw_val.len(),
        epochs: report.epochs,
        best_epoch: report.best_epoch,
        stop: format!("{:?}", report.stop),
        train_mse: report.train_mse(),
        validation_mse: report.val_mse(),
        final_mu: report.history.last().map_or(f64::NAN, |e| e.mu),
        validation_bit_accuracy: bits as f64 / (3 * n_val) as f64,
        validation_state_accuracy: states as f64 / n_val as f64,
        validation_state_accuracy_near_pi: near_ok as f64 / near.max(1) as f64,
        content_hash: hash,
        settings: settings.clone(),
    };
    Ok(Trained { net, json, report: rep })
}

/// Default LM settings for a config: scaling from the DTC bands (spec §7.2).
pub fn default_settings(base: &Test1Config) -> LmSettings {
    LmSettings {
        scaling: InputScaling {
            h_torque_nm: base.control.torque_band_nm,
            h_flux_wb: base.control.flux_band_wb,
        },
        ..LmSettings::default()
    }
}
