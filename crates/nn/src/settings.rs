//! Levenberg–Marquardt training settings and reports (spec motor-control §7.1). Plain serde data, so
//! the weights document can record them even in builds without the `train` feature.

use crate::error::WeightsError;
use crate::inputs::InputScaling;
use crate::mlp::{Accuracy, InitScheme};
use core::fmt;
use serde::{Deserialize, Serialize};
use std::vec::Vec;

/// Settings of [`train_lm`](crate::train::train_lm), with MATLAB `trainlm` defaults (spec §7.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LmSettings {
    /// Seed of the pinned SplitMix64 that initialises the weights. Default 1.
    pub seed: u64,
    /// Initialisation scheme. Default Nguyen–Widrow.
    pub init: InitScheme,
    /// Input scaling the training inputs were encoded with; stored with the weights. Default
    /// h_T = 0.5 N·m, h_ψ = 0.002 Wb (spec §3.3).
    pub scaling: InputScaling<f64>,
    /// Maximum number of epochs (LM iterations). Default 1000.
    pub epochs: u32,
    /// Stop when the training MSE is ≤ this. Default 0.
    pub goal_mse: f64,
    /// Stop when the gradient norm ‖∇SSE‖ = 2‖Jᵀe‖ is ≤ this. Default 1e-7.
    pub min_grad: f64,
    /// Initial damping μ₀. Default 1e-3.
    pub mu_init: f64,
    /// μ factor after an accepted step. Default 0.1.
    pub mu_dec: f64,
    /// μ factor after a rejected step. Default 10.
    pub mu_inc: f64,
    /// Stop when μ reaches this. Default 1e10.
    pub mu_max: f64,
    /// Validation stop after this many epochs without a new best validation MSE. Default 6.
    pub max_fail: u32,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            seed: 1,
            init: InitScheme::NguyenWidrow,
            scaling: InputScaling::default(),
            epochs: 1000,
            goal_mse: 0.0,
            min_grad: 1e-7,
            mu_init: 1e-3,
            mu_dec: 0.1,
            mu_inc: 10.0,
            mu_max: 1e10,
            max_fail: 6,
        }
    }
}

impl LmSettings {
    /// Checks the settings: μ₀ > 0, 0 < μ_dec < 1, μ_inc > 1, μ_max > μ₀, goal ≥ 0, min_grad ≥ 0,
    /// max_fail ≥ 1, and the scaling.
    pub fn validate(&self) -> Result<(), TrainError> {
        let check = |field: &'static str, value: f64, ok: bool, expected: &'static str| {
            if ok && value.is_finite() { Ok(()) } else { Err(TrainError::Setting { field, value, expected }) }
        };
        check("mu_init", self.mu_init, self.mu_init > 0.0, "must be a finite number > 0")?;
        check("mu_dec", self.mu_dec, self.mu_dec > 0.0 && self.mu_dec < 1.0, "must be in (0, 1)")?;
        check("mu_inc", self.mu_inc, self.mu_inc > 1.0, "must be a finite number > 1")?;
        check("mu_max", self.mu_max, self.mu_max > self.mu_init, "must be finite and > mu_init")?;
        check("goal_mse", self.goal_mse, self.goal_mse >= 0.0, "must be a finite number >= 0")?;
        check("min_grad", self.min_grad, self.min_grad >= 0.0, "must be a finite number >= 0")?;
        check("max_fail", f64::from(self.max_fail), self.max_fail >= 1, "must be >= 1")?;
        self.scaling.validate().map_err(TrainError::Weights)
    }
}

/// Why training stopped (MATLAB `trainlm` criteria, checked in this order at the top of each epoch).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Training MSE ≤ `goal_mse`.
    GoalMet,
    /// `epochs` iterations done.
    MaxEpochs,
    /// Gradient norm ≤ `min_grad`.
    MinGradient,
    /// μ ≥ `mu_max` (no step could reduce the error).
    MaxMu,
    /// `max_fail` epochs in a row without a new best validation MSE.
    ValidationStop,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::GoalMet => "performance goal met",
            Self::MaxEpochs => "maximum epoch reached",
            Self::MinGradient => "minimum gradient reached",
            Self::MaxMu => "maximum mu reached",
            Self::ValidationStop => "validation stop",
        })
    }
}

/// State after one epoch (epoch 0 = the initial network, before any step).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// Epoch index.
    pub epoch: u32,
    /// Training MSE of the current network.
    pub train_mse: f64,
    /// Validation MSE of the current network (`None` without a validation set).
    pub val_mse: Option<f64>,
    /// Damping μ after this epoch.
    pub mu: f64,
    /// Gradient norm ‖∇SSE‖ = 2‖Jᵀe‖ at the current network.
    pub gradient: f64,
    /// Epochs since the best validation MSE.
    pub val_fail: u32,
    /// True if this epoch's step was accepted (the training MSE decreased).
    pub accepted: bool,
    /// Number of μ values tried in this epoch (1 + rejections).
    pub trials: u32,
}

/// Full training record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainReport {
    /// Number of epochs run (index of the last epoch).
    pub epochs: u32,
    /// Epoch of the returned network: the best validation MSE (the last epoch without validation
    /// data), as MATLAB returns `best.net`.
    pub best_epoch: u32,
    /// Why training stopped.
    pub stop: StopReason,
    /// One entry per epoch, index = epoch.
    pub history: Vec<EpochReport>,
}

impl TrainReport {
    /// Training MSE per epoch.
    pub fn train_mse(&self) -> Vec<f64> {
        self.history.iter().map(|e| e.train_mse).collect()
    }
    /// Validation MSE per epoch (`None` without validation data).
    pub fn val_mse(&self) -> Vec<Option<f64>> {
        self.history.iter().map(|e| e.val_mse).collect()
    }
    /// μ per epoch.
    pub fn mu(&self) -> Vec<f64> {
        self.history.iter().map(|e| e.mu).collect()
    }
    /// The summary stored in the weights document (accuracies left empty for the caller).
    pub fn summary(&self) -> TrainSummary {
        let best = self.history.get(self.best_epoch as usize);
        TrainSummary {
            epochs: self.epochs,
            best_epoch: self.best_epoch,
            stop: self.stop,
            train_mse: best.map_or(f64::NAN, |e| e.train_mse),
            val_mse: best.and_then(|e| e.val_mse),
            final_mu: self.history.last().map_or(f64::NAN, |e| e.mu),
            train_accuracy: None,
            val_accuracy: None,
        }
    }
}

/// Training summary recorded in the weights document.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainSummary {
    /// Epochs run.
    pub epochs: u32,
    /// Epoch of the stored network.
    pub best_epoch: u32,
    /// Why training stopped.
    pub stop: StopReason,
    /// Training MSE of the stored network.
    pub train_mse: f64,
    /// Validation MSE of the stored network.
    #[serde(default)]
    pub val_mse: Option<f64>,
    /// μ at the end.
    pub final_mu: f64,
    /// Accuracy on the training set (see [`crate::accuracy`]).
    #[serde(default)]
    pub train_accuracy: Option<Accuracy>,
    /// Accuracy on the validation set.
    #[serde(default)]
    pub val_accuracy: Option<Accuracy>,
}

/// Training could not start: the data or the settings are invalid.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum TrainError {
    /// Inputs and targets of a set differ in length.
    LengthMismatch {
        /// `"training"` or `"validation"`.
        set: &'static str,
        /// Number of input rows.
        inputs: usize,
        /// Number of target rows.
        targets: usize,
    },
    /// The training set is empty.
    EmptyTrainingSet,
    /// A sample holds NaN or infinity.
    NonFinite {
        /// `"training inputs"`, `"training targets"`, `"validation inputs"`, `"validation targets"`.
        what: &'static str,
        /// Sample index.
        sample: usize,
    },
    /// A setting is out of range.
    Setting {
        /// Field of [`LmSettings`].
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The network could not be built (input count, scaling).
    Weights(WeightsError),
}

impl fmt::Display for TrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::LengthMismatch { set, inputs, targets } => {
                write!(f, "{set} set: {inputs} input rows but {targets} target rows")
            }
            Self::EmptyTrainingSet => f.write_str("the training set is empty"),
            Self::NonFinite { what, sample } => write!(f, "{what}: sample {sample} is not finite"),
            Self::Setting { field, value, expected } => {
                write!(f, "invalid training setting `{field}` = {value}: {expected}")
            }
            Self::Weights(e) => write!(f, "cannot build the network: {e}"),
        }
    }
}

impl core::error::Error for TrainError {
    fn source(&self) -> Option<&(dyn core::error::Error + 'static)> {
        match self {
            Self::Weights(e) => Some(e),
            _ => None,
        }
    }
}

impl From<WeightsError> for TrainError {
    fn from(e: WeightsError) -> Self {
        Self::Weights(e)
    }
}
