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

/// One dense layer as trained elsewhere: `w[out][in]` (the layout of PyTorch `nn.Linear.weight`)
/// and the bias `b[out]`.
pub type Layer = (Vec<Vec<f64>>, Vec<f64>);

/// Builds a verified weights document (JSON) from three layers trained elsewhere (hidden 1,
/// hidden 2, output; spec motor-control §7.1): a first layer of 3 inputs is the raw angle encoding,
/// of 4 the sin/cos one. `h_torque_nm`, `h_flux_wb` are the input scaling used in training.
/// Errors name `layers`.
pub fn document_from_layers(layers: &[Layer], h_torque_nm: f64, h_flux_wb: f64) -> Result<String> {
    let err = |message: String| EngineError::Config { field: "layers".into(), message };
    let [(w1, b1), (w2, b2), (w3, b3)] = layers else {
        return Err(err(format!("need 3 (W, b) layers, got {}", layers.len())));
    };
    let scaling = nn::InputScaling { h_torque_nm, h_flux_wb };
    let doc = match w1.first().map_or(0, |r| r.len()) {
        3 => nn::Mlp::<f64, 3>::from_layers(w1, b1, w2, b2, w3, b3, scaling).map(|n| n.to_json(None)),
        4 => nn::Mlp::<f64, 4>::from_layers(w1, b1, w2, b2, w3, b3, scaling).map(|n| n.to_json(None)),
        n => return Err(err(format!("first layer must take 3 or 4 inputs, got {n}"))),
    };
    doc.map_err(|e| err(e.to_string()))
}
