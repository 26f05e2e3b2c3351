//! The committed DTNC networks (`models/dtnc-raw.json`, `models/dtnc-sincos.json`), compiled into
//! the engine so every shell (CLI, Python) runs the same weights; their content hash is verified
//! when they are loaded.

use crate::config::DtncModel;
use crate::error::{EngineError, Result};
use nn::{AnyMlp, WeightsDocument};

/// The raw-angle (3-10-10-3) network document.
pub const RAW_JSON: &str = include_str!("../../../models/dtnc-raw.json");
/// The sin/cos (4-10-10-3) network document.
pub const SINCOS_JSON: &str = include_str!("../../../models/dtnc-sincos.json");

/// Parses and verifies a weights document.
pub fn parse(json: &str) -> Result<AnyMlp<f64>> {
    WeightsDocument::from_json(json)
        .and_then(|d| d.to_any())
        .map_err(|e| EngineError::Config { field: "control.dtnc_model".into(), message: e.to_string() })
}

/// Loads a committed network.
pub fn committed(which: DtncModel) -> Result<AnyMlp<f64>> {
    parse(match which {
        DtncModel::Raw => RAW_JSON,
        DtncModel::SinCos => SINCOS_JSON,
    })
}
