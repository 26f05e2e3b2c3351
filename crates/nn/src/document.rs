//! The weights document: JSON with metadata and a sha256 content hash (spec motor-control §7.1:
//! "the trained weights are stored in the repository as data, with their hash checked").
//!
//! ```text
//! {
//!   "format": "evtraction.nn.mlp",            // fixed tag
//!   "version": 1,
//!   "topology": { "inputs": 3, "hidden": [10, 10], "outputs": 3, "parameters": 183 },
//!   "activations": { "hidden": "logsig", "output": "purelin" },
//!   "input": { "angle_encoding": "raw" | "sin_cos",
//!              "h_torque_nm": 0.5, "h_flux_wb": 0.002,
//!              "normalisation": "x1 = clamp(e_T/(4 h_T), -1, 1); ..." },   // informational
//!   "layers": [ { "weights": [[..NI..] ×10], "biases": [..10..] },         // layer 1
//!               { "weights": [[..10..] ×10], "biases": [..10..] },         // layer 2
//!               { "weights": [[..10..] ×3],  "biases": [..3..] } ],        // layer 3 (S_a, S_b, S_c)
//!   "training": null | { "method": "levenberg_marquardt", "data_digest": "...",
//!                        "settings": {LmSettings} | null, "report": {TrainSummary} | null,
//!                        "notes": "..." | null },
//!   "content_hash": { "algorithm": "sha256", "hex": "64 hex digits" }
//! }
//! ```
//!
//! Weight rows are neurons and columns inputs (PyTorch `Linear.weight` layout). Numbers are written
//! as shortest round-trip decimals and parsed exactly, so a round trip preserves every bit.
//!
//! **Content hash**: sha256 of the canonical bytes ([`canonical_bytes`]): the ASCII tag
//! `evtraction.nn.mlp.v1` and one 0 byte; the layer sizes NI, 10, 10, 3 as u32 little-endian; the
//! encoding as one byte (0 = raw, 1 = sin/cos); h_T and h_ψ as f64 little-endian; then every
//! parameter as f64 little-endian in the canonical order of [`crate::mlp`]. The metadata
//! (`training`, `normalisation`) is not hashed. Unknown JSON fields are ignored.

use crate::AnyMlp;
use crate::error::WeightsError;
use crate::inputs::{AngleEncoding, InputScaling};
use crate::mlp::{HIDDEN, Mlp, OUTPUTS};
use crate::settings::{LmSettings, TrainSummary};
use numerics::Real;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

/// The `format` tag.
pub const FORMAT: &str = "evtraction.nn.mlp";
/// The document version this build writes and reads.
pub const VERSION: u32 = 1;
/// Domain tag at the start of the canonical bytes (followed by one 0 byte).
pub const HASH_DOMAIN: &str = "evtraction.nn.mlp.v1";
/// Informational description of the input normalisation (spec §7.2).
pub const NORMALISATION: &str = "x1 = clamp(e_T/(4 h_T), -1, 1); x2 = clamp(e_psi/(4 h_psi), -1, 1); \
raw: x3 = theta_s/pi with theta_s in (-pi, pi]; sin_cos: x3 = sin(theta_s), x4 = cos(theta_s)";

/// Layer sizes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Topology {
    /// Inputs NI (3 raw, 4 sin/cos).
    pub inputs: usize,
    /// Hidden layer sizes ([10, 10]).
    pub hidden: Vec<usize>,
    /// Outputs (3).
    pub outputs: usize,
    /// Parameter count (183 or 193).
    pub parameters: usize,
}

/// Activation function names (MATLAB names).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Activations {
    /// Hidden layers: `"logsig"`.
    pub hidden: String,
    /// Output layer: `"purelin"`.
    pub output: String,
}

/// Input encoding and scaling (spec §7.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InputDoc {
    /// `"raw"` or `"sin_cos"`.
    pub angle_encoding: AngleEncoding,
    /// h_T [N·m].
    pub h_torque_nm: f64,
    /// h_ψ [Wb].
    pub h_flux_wb: f64,
    /// Human-readable normalisation (not checked, not hashed).
    #[serde(default)]
    pub normalisation: String,
}

/// One layer: weights (rows = neurons) and biases.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayerDoc {
    /// Weight matrix, one row per neuron.
    pub weights: Vec<Vec<f64>>,
    /// Biases, one per neuron.
    pub biases: Vec<f64>,
}

/// Where the weights came from (not hashed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingMeta {
    /// `"levenberg_marquardt"` for this crate's trainer, anything else for external tools.
    pub method: String,
    /// Digest of the training data set, as given by the caller (e.g. sha256 of the dataset file).
    pub data_digest: String,
    /// LM settings, when trained here.
    #[serde(default)]
    pub settings: Option<LmSettings>,
    /// Training summary.
    #[serde(default)]
    pub report: Option<TrainSummary>,
    /// Free text.
    #[serde(default)]
    pub notes: Option<String>,
}

impl TrainingMeta {
    /// Metadata of a training run of [`crate::train::train_lm`].
    pub fn levenberg_marquardt(data_digest: &str, settings: &LmSettings, report: TrainSummary) -> Self {
        Self {
            method: "levenberg_marquardt".to_string(),
            data_digest: data_digest.to_string(),
            settings: Some(settings.clone()),
            report: Some(report),
            notes: None,
        }
    }
}

/// Content hash record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContentHash {
    /// `"sha256"`.
    pub algorithm: String,
    /// Lower-case hex digest of the canonical bytes.
    pub hex: String,
}

/// The weights document (module doc gives the JSON layout).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightsDocument {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Layer sizes.
    pub topology: Topology,
    /// Activation names.
    pub activations: Activations,
    /// Encoding and scaling.
    pub input: InputDoc,
    /// The three layers.
    pub layers: Vec<LayerDoc>,
    /// Provenance (not hashed).
    #[serde(default)]
    pub training: Option<TrainingMeta>,
    /// sha256 of the canonical bytes.
    pub content_hash: ContentHash,
}

/// Canonical bytes of a network (module doc); f32 nets are widened exactly to f64.
pub fn canonical_bytes<T: Real, const NI: usize>(net: &Mlp<T, NI>) -> Vec<u8> {
    let mut out = Vec::with_capacity(HASH_DOMAIN.len() + 1 + 16 + 1 + 16 + 8 * Mlp::<T, NI>::N_PARAMS);
    out.extend_from_slice(HASH_DOMAIN.as_bytes());
    out.push(0);
    for n in [NI, HIDDEN, HIDDEN, OUTPUTS] {
        out.extend_from_slice(&(n as u32).to_le_bytes());
    }
    out.push(match net.encoding() {
        AngleEncoding::Raw => 0,
        AngleEncoding::SinCos => 1,
    });
    out.extend_from_slice(&net.scaling().h_torque_nm.to_f64().to_le_bytes());
    out.extend_from_slice(&net.scaling().h_flux_wb.to_f64().to_le_bytes());
    net.for_each_param(|p| out.extend_from_slice(&p.to_f64().to_le_bytes()));
    out
}

/// sha256 of [`canonical_bytes`].
pub fn content_hash<T: Real, const NI: usize>(net: &Mlp<T, NI>) -> [u8; 32] {
    Sha256::digest(canonical_bytes(net)).into()
}

/// Lower-case hex of [`content_hash`].
pub fn content_hash_hex<T: Real, const NI: usize>(net: &Mlp<T, NI>) -> String {
    let mut s = String::with_capacity(64);
    for b in content_hash(net) {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

fn layer_doc<T: Real, const I: usize, const O: usize>(l: &crate::mlp::Dense<T, I, O>) -> LayerDoc {
    LayerDoc {
        weights: l.weights.iter().map(|r| r.iter().map(|v| v.to_f64()).collect()).collect(),
        biases: l.biases.iter().map(|v| v.to_f64()).collect(),
    }
}

impl WeightsDocument {
    /// The document of `net` with optional provenance.
    pub fn from_mlp<T: Real, const NI: usize>(net: &Mlp<T, NI>, training: Option<TrainingMeta>) -> Self {
        Self {
            format: FORMAT.to_string(),
            version: VERSION,
            topology: Topology {
                inputs: NI,
                hidden: vec![HIDDEN, HIDDEN],
                outputs: OUTPUTS,
                parameters: Mlp::<T, NI>::N_PARAMS,
            },
            activations: Activations { hidden: "logsig".to_string(), output: "purelin".to_string() },
            input: InputDoc {
                angle_encoding: net.encoding(),
                h_torque_nm: net.scaling().h_torque_nm.to_f64(),
                h_flux_wb: net.scaling().h_flux_wb.to_f64(),
                normalisation: NORMALISATION.to_string(),
            },
            layers: vec![layer_doc(net.layer1()), layer_doc(net.layer2()), layer_doc(net.layer3())],
            training,
            content_hash: ContentHash { algorithm: "sha256".to_string(), hex: content_hash_hex(net) },
        }
    }

    /// Pretty-printed JSON (ends with a newline).
    pub fn to_json(&self) -> String {
        // Serialising plain structs of strings, integers and finite floats cannot fail.
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Parses JSON (structure only; [`Self::to_mlp`] verifies).
    pub fn from_json(text: &str) -> Result<Self, WeightsError> {
        serde_json::from_str(text).map_err(|e| WeightsError::Json { message: e.to_string() })
    }

    /// Checks everything but the layer values: format, version, topology against `NI`,
    /// activations, encoding.
    fn check_header<const NI: usize>(&self) -> Result<(), WeightsError> {
        if self.format != FORMAT {
            return Err(WeightsError::Format { found: self.format.clone() });
        }
        if self.version != VERSION {
            return Err(WeightsError::Version { expected: VERSION, found: self.version });
        }
        let t = &self.topology;
        let topo = |field, expected, found| {
            if expected == found { Ok(()) } else { Err(WeightsError::Topology { field, expected, found }) }
        };
        topo("inputs", NI, t.inputs)?;
        topo("hidden layers", 2, t.hidden.len())?;
        topo("hidden[0]", HIDDEN, t.hidden[0])?;
        topo("hidden[1]", HIDDEN, t.hidden[1])?;
        topo("outputs", OUTPUTS, t.outputs)?;
        topo("parameters", Mlp::<f64, NI>::N_PARAMS, t.parameters)?;
        for (layer, expected, found) in
            [("hidden", "logsig", &self.activations.hidden), ("output", "purelin", &self.activations.output)]
        {
            if found != expected {
                return Err(WeightsError::Activation { layer, expected, found: found.clone() });
            }
        }
        if self.input.angle_encoding.inputs() != NI {
            return Err(WeightsError::EncodingMismatch { encoding: self.input.angle_encoding, inputs: NI });
        }
        if self.content_hash.algorithm != "sha256" {
            return Err(WeightsError::HashAlgorithm { found: self.content_hash.algorithm.clone() });
        }
        if self.layers.len() != 3 {
            return Err(WeightsError::Shape {
                layer: 0,
                what: "layers",
                expected: 3,
                found: self.layers.len(),
            });
        }
        Ok(())
    }

    /// The verified network: topology must be NI-10-10-3 with logsig/purelin, the encoding must
    /// fit NI, all shapes right, all values finite, and the content hash must match.
    pub fn to_mlp<const NI: usize>(&self) -> Result<Mlp<f64, NI>, WeightsError> {
        self.check_header::<NI>()?;
        let [l1, l2, l3] = [&self.layers[0], &self.layers[1], &self.layers[2]];
        let scaling = InputScaling { h_torque_nm: self.input.h_torque_nm, h_flux_wb: self.input.h_flux_wb };
        let net = Mlp::from_layers(
            &l1.weights,
            &l1.biases,
            &l2.weights,
            &l2.biases,
            &l3.weights,
            &l3.biases,
            scaling,
        )?;
        let computed = content_hash_hex(&net);
        if !computed.eq_ignore_ascii_case(&self.content_hash.hex) {
            return Err(WeightsError::HashMismatch { stored: self.content_hash.hex.clone(), computed });
        }
        Ok(net)
    }

    /// The verified network of whichever encoding the document declares.
    pub fn to_any(&self) -> Result<AnyMlp<f64>, WeightsError> {
        match self.input.angle_encoding {
            AngleEncoding::Raw => self.to_mlp::<3>().map(AnyMlp::Raw),
            AngleEncoding::SinCos => self.to_mlp::<4>().map(AnyMlp::SinCos),
        }
    }
}

impl<T: Real, const NI: usize> Mlp<T, NI> {
    /// sha256 hex of the canonical bytes (see [`crate::document`]).
    pub fn content_hash_hex(&self) -> String {
        content_hash_hex(self)
    }

    /// The JSON weights document of this net (see [`crate::document`]).
    pub fn to_json(&self, training: Option<TrainingMeta>) -> String {
        WeightsDocument::from_mlp(self, training).to_json()
    }
}

impl<const NI: usize> Mlp<f64, NI> {
    /// Parses and verifies a JSON weights document (see [`WeightsDocument::to_mlp`]).
    pub fn from_json(text: &str) -> Result<Self, WeightsError> {
        WeightsDocument::from_json(text)?.to_mlp()
    }
}
