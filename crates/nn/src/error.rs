//! Typed errors of weight construction and loading (no panics on user input).

use crate::inputs::AngleEncoding;
use core::fmt;
#[cfg(feature = "std")]
use std::string::String;

/// Weights could not be built, parsed or verified. Each variant names what is wrong.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum WeightsError {
    /// A scaling half-band (`h_torque_nm` [N·m] or `h_flux_wb` [Wb]) is not a finite number > 0.
    Scaling {
        /// Field name with its unit suffix.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A weight or bias is NaN or infinite.
    NonFinite {
        /// Layer, 1-based (1, 2 = hidden, 3 = output).
        layer: usize,
        /// `"weights"` or `"biases"`.
        what: &'static str,
        /// Flat index inside that array (row-major for weights).
        index: usize,
    },
    /// The input count has no angle encoding (3 = raw angle, 4 = sin/cos; spec §7.2).
    UnsupportedInputs {
        /// Requested number of inputs.
        inputs: usize,
    },
    /// The declared angle encoding does not fit the number of inputs.
    EncodingMismatch {
        /// Declared encoding.
        encoding: AngleEncoding,
        /// Number of inputs of the network.
        inputs: usize,
    },
    /// An array has the wrong length.
    Shape {
        /// Layer, 1-based; 0 for the flat parameter vector.
        layer: usize,
        /// `"weight rows"`, `"weight columns"`, `"biases"`, `"layers"` or `"parameters"`.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A topology field of the weights document disagrees with the network type.
    Topology {
        /// `"inputs"`, `"hidden layers"`, `"hidden[0]"`, `"hidden[1]"`, `"outputs"`, `"parameters"`.
        field: &'static str,
        /// Expected value.
        expected: usize,
        /// Value found.
        found: usize,
    },
    /// Unsupported document version.
    Version {
        /// Version this build reads.
        expected: u32,
        /// Version found.
        found: u32,
    },
    /// The document's `format` tag is not `evtraction.nn.mlp`.
    #[cfg(feature = "std")]
    Format {
        /// Tag found.
        found: String,
    },
    /// An activation function is not the one of spec §7.1 (logsig hidden, purelin output).
    #[cfg(feature = "std")]
    Activation {
        /// `"hidden"` or `"output"`.
        layer: &'static str,
        /// Expected name.
        expected: &'static str,
        /// Name found.
        found: String,
    },
    /// The content hash algorithm is not `sha256`.
    #[cfg(feature = "std")]
    HashAlgorithm {
        /// Algorithm found.
        found: String,
    },
    /// The stored content hash does not match the weights (tampered or corrupted file).
    #[cfg(feature = "std")]
    HashMismatch {
        /// Hash stored in the document (hex).
        stored: String,
        /// Hash computed from the weights (hex).
        computed: String,
    },
    /// The text is not valid JSON or does not have the document's structure.
    #[cfg(feature = "std")]
    Json {
        /// serde_json's message (with line and column).
        message: String,
    },
}

impl fmt::Display for WeightsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Scaling { field, value } => {
                write!(f, "invalid scaling `{field}` = {value}: must be a finite number > 0")
            }
            Self::NonFinite { layer, what, index } => {
                write!(f, "layer {layer} {what}[{index}] is not a finite number")
            }
            Self::UnsupportedInputs { inputs } => {
                write!(f, "a network with {inputs} inputs has no angle encoding (3 = raw angle, 4 = sin/cos)")
            }
            Self::EncodingMismatch { encoding, inputs } => write!(
                f,
                "angle encoding `{}` needs {} inputs, the network has {inputs}",
                encoding.as_str(),
                encoding.inputs()
            ),
            Self::Shape { layer, what, expected, found } => {
                if *layer == 0 {
                    write!(f, "{what}: expected length {expected}, found {found}")
                } else {
                    write!(f, "layer {layer} {what}: expected length {expected}, found {found}")
                }
            }
            Self::Topology { field, expected, found } => {
                write!(f, "topology `{field}`: expected {expected}, found {found}")
            }
            Self::Version { expected, found } => {
                write!(f, "weights document version {found} is not supported (expected {expected})")
            }
            #[cfg(feature = "std")]
            Self::Format { found } => {
                write!(f, "`format` is `{found}`, expected `{}`", crate::document::FORMAT)
            }
            #[cfg(feature = "std")]
            Self::Activation { layer, expected, found } => {
                write!(f, "{layer} activation is `{found}`, expected `{expected}`")
            }
            #[cfg(feature = "std")]
            Self::HashAlgorithm { found } => {
                write!(f, "content hash algorithm `{found}` is not supported (expected `sha256`)")
            }
            #[cfg(feature = "std")]
            Self::HashMismatch { stored, computed } => {
                write!(f, "content hash mismatch: the document says {stored}, the weights hash to {computed}")
            }
            #[cfg(feature = "std")]
            Self::Json { message } => write!(f, "weights document is not valid: {message}"),
        }
    }
}

impl core::error::Error for WeightsError {}
