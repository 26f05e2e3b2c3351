#![doc = include_str!("../README.md")]
#![no_std]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod any;
pub mod error;
pub mod inputs;
pub mod mlp;
pub mod prng;

#[cfg(feature = "std")]
pub mod document;
#[cfg(feature = "std")]
pub mod settings;
#[cfg(feature = "train")]
pub mod train;

pub use any::AnyMlp;
pub use error::WeightsError;
pub use inputs::{AngleEncoding, InputScaling};
pub use mlp::{Accuracy, Dense, HIDDEN, InitScheme, Mlp, MlpRaw, MlpSinCos, OUTPUTS, accuracy, logsig, mse};
pub use prng::SplitMix64;

#[cfg(feature = "std")]
pub use document::{TrainingMeta, WeightsDocument, canonical_bytes, content_hash, content_hash_hex};
#[cfg(feature = "std")]
pub use settings::{EpochReport, LmSettings, StopReason, TrainError, TrainReport, TrainSummary};
#[cfg(feature = "train")]
pub use train::{jacobian, split_every_nth, train_lm, train_lm_from};
