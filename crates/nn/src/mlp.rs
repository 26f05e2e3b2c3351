//! The fixed-size DTNC multilayer perceptron: NI-10-10-3, logsig hidden layers, purelin output
//! (spec motor-control §7.1), its input normalisation (§7.2) and its decision rule (§7.1, §7.4(3)).
//!
//! Inference is allocation-free and cannot fail; every construction path validates.
//!
//! **Canonical parameter order** (the flat vector of training, the Jacobian columns and the content
//! hash): layer 1 weights row-major (row = hidden neuron, column = input), layer 1 biases, layer 2
//! weights row-major, layer 2 biases, layer 3 weights row-major (row = output S_a, S_b, S_c), layer 3
//! biases. This is also the order of a PyTorch `state_dict` of three `nn.Linear` layers
//! (`weight` has shape (out, in)).

use crate::error::WeightsError;
use crate::inputs::{AngleEncoding, InputScaling};
use crate::prng::SplitMix64;
use numerics::gateway;
use numerics::{Kernels, Real};
use serde::{Deserialize, Serialize};

/// Neurons per hidden layer (spec §7.1).
pub const HIDDEN: usize = 10;
/// Outputs S_a, S_b, S_c (spec §7.1).
pub const OUTPUTS: usize = 3;

/// logsig(n) = 1/(1 + e⁻ⁿ) (MATLAB `logsig`, PyTorch `Sigmoid`).
#[inline]
pub fn logsig<T: Real>(n: T) -> T {
    T::ONE / (T::ONE + (-n).exp())
}

/// [`logsig`] of every lane, with the exponentials evaluated together by [`Real::exp_lanes`]: the
/// same operations (−n, eˣ, 1 + e, 1/that), so each lane has exactly the bits of `logsig(n[i])`.
#[inline]
pub fn logsig_lanes<T: Real, const N: usize>(n: [T; N]) -> [T; N] {
    logsig_lanes_with(n, Kernels::Libm)
}

/// [`logsig_lanes`] with the chosen f64 eˣ kernels ([`Kernels::Own`]: the `fast` scheme's own eˣ,
/// ≤ 1 ulp, other bits; f32 ignores the choice).
#[inline]
pub fn logsig_lanes_with<T: Real, const N: usize>(n: [T; N], kernels: Kernels) -> [T; N] {
    let mut m = n;
    for v in m.iter_mut() {
        *v = -*v;
    }
    let mut a = T::exp_lanes_with(m, kernels);
    for v in a.iter_mut() {
        *v = T::ONE / (T::ONE + *v);
    }
    a
}

/// A fully connected layer with `I` inputs and `O` neurons: n = W x + b.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dense<T, const I: usize, const O: usize> {
    /// Weights, one row per neuron (shape O × I, like PyTorch's `Linear.weight`).
    pub weights: [[T; I]; O],
    /// Biases, one per neuron.
    pub biases: [T; O],
}

impl<T: Real, const I: usize, const O: usize> Dense<T, I, O> {
    /// All zeros.
    pub fn zeros() -> Self {
        Self { weights: [[T::ZERO; I]; O], biases: [T::ZERO; O] }
    }

    /// Net input n_o = (Σ_i w_oi x_i, summed in order i = 0, 1, …) + b_o. No FMA.
    #[inline]
    pub fn affine(&self, x: &[T; I]) -> [T; O] {
        let mut n = [T::ZERO; O];
        for ((n_o, row), b) in n.iter_mut().zip(&self.weights).zip(&self.biases) {
            let mut s = T::ZERO;
            for (w, xi) in row.iter().zip(x) {
                s += *w * *xi;
            }
            *n_o = s + *b;
        }
        n
    }

    fn cast<U: Real>(&self) -> Dense<U, I, O> {
        let mut out = Dense::<U, I, O>::zeros();
        for (ro, ri) in out.weights.iter_mut().zip(&self.weights) {
            for (o, i) in ro.iter_mut().zip(ri) {
                *o = U::from_f64(i.to_f64());
            }
        }
        for (o, i) in out.biases.iter_mut().zip(&self.biases) {
            *o = U::from_f64(i.to_f64());
        }
        out
    }

    fn check_finite(&self, layer: usize) -> Result<(), WeightsError> {
        for (index, w) in self.weights.iter().flatten().enumerate() {
            if !w.is_finite() {
                return Err(WeightsError::NonFinite { layer, what: "weights", index });
            }
        }
        for (index, b) in self.biases.iter().enumerate() {
            if !b.is_finite() {
                return Err(WeightsError::NonFinite { layer, what: "biases", index });
            }
        }
        Ok(())
    }

    fn from_slices<R: AsRef<[f64]>>(layer: usize, w: &[R], b: &[f64]) -> Result<Self, WeightsError> {
        if w.len() != O {
            return Err(WeightsError::Shape { layer, what: "weight rows", expected: O, found: w.len() });
        }
        if b.len() != O {
            return Err(WeightsError::Shape { layer, what: "biases", expected: O, found: b.len() });
        }
        let mut out = Self::zeros();
        for (dst, src) in out.weights.iter_mut().zip(w) {
            let src = src.as_ref();
            if src.len() != I {
                return Err(WeightsError::Shape {
                    layer,
                    what: "weight columns",
                    expected: I,
                    found: src.len(),
                });
            }
            for (d, s) in dst.iter_mut().zip(src) {
                *d = T::from_f64(*s);
            }
        }
        for (d, s) in out.biases.iter_mut().zip(b) {
            *d = T::from_f64(*s);
        }
        Ok(out)
    }
}

/// Weight initialisation scheme (spec §7.1). Both use exactly `S·R` draws of the pinned
/// [`SplitMix64`] per layer (S neurons, R inputs), layers in order 1, 2, 3, weights row-major; the
/// biases use no draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitScheme {
    /// Nguyen–Widrow as in MATLAB `initnw`: uniform directions in [−1, 1)^R normalised per row,
    /// magnitude 0.7·S^(1/R), biases spread by `linspace(−1, 1, S)·sign(w_i1)`, mapped to the
    /// activation's active region (logsig [−4, 4], purelin [−1, 1]) and to the layer's input range
    /// ([−1, 1] for the normalised inputs, [0, 1] after a logsig).
    #[default]
    NguyenWidrow,
    /// Glorot/Xavier uniform: w ~ U[−√(6/(R+S)), √(6/(R+S))), biases 0.
    Xavier,
}

/// Initialises one layer in f64 (see [`InitScheme`]).
fn init_layer<const I: usize, const O: usize>(
    scheme: InitScheme,
    rng: &mut SplitMix64,
    active_half_range: f64,
    input_range: (f64, f64),
) -> Dense<f64, I, O> {
    let mut l = Dense::<f64, I, O>::zeros();
    for w in l.weights.iter_mut().flatten() {
        *w = rng.next_symmetric();
    }
    match scheme {
        InitScheme::Xavier => {
            let lim = Real::sqrt(6.0 / (I + O) as f64);
            for w in l.weights.iter_mut().flatten() {
                *w *= lim;
            }
        }
        InitScheme::NguyenWidrow => {
            let mag = 0.7 * gateway::pow(O as f64, 1.0 / I as f64);
            for (i, (row, b)) in l.weights.iter_mut().zip(l.biases.iter_mut()).enumerate() {
                let mut ss = 0.0;
                for w in row.iter() {
                    ss += *w * *w;
                }
                let norm = Real::sqrt(ss);
                if norm > 0.0 {
                    for w in row.iter_mut() {
                        *w = mag * (*w / norm);
                    }
                } else {
                    // Probability ~2⁻⁵³ per draw; keep the row usable and deterministic.
                    row[0] = mag;
                }
                let spread = if O > 1 { -1.0 + 2.0 * i as f64 / (O - 1) as f64 } else { 0.0 };
                *b = mag * spread * row[0].signum0();
                // Net inputs from [−1, 1] to the active region [−a, a].
                for w in row.iter_mut() {
                    *w *= active_half_range;
                }
                *b *= active_half_range;
                // Inputs from `input_range` to [−1, 1]: x' = cx·x + cy.
                let (lo, hi) = input_range;
                let cx = 2.0 / (hi - lo);
                let cy = 1.0 - hi * cx;
                let mut shift = 0.0;
                for w in row.iter() {
                    shift += *w * cy;
                }
                *b += shift;
                for w in row.iter_mut() {
                    *w *= cx;
                }
            }
        }
    }
    l
}

/// A layer's weights stored column by column (`cols[i][o]` = w_oi), derived from a [`Dense`] for the
/// forward pass: accumulating one column at a time into all O sums lets LLVM vectorise across
/// neurons, while each neuron still sums its products in the order i = 0, 1, … of
/// [`Dense::affine`].
#[derive(Clone, Copy, Debug, PartialEq)]
struct Columns<T, const I: usize, const O: usize> {
    cols: [[T; O]; I],
}

impl<T: Real, const I: usize, const O: usize> Columns<T, I, O> {
    fn of(d: &Dense<T, I, O>) -> Self {
        let mut cols = [[T::ZERO; O]; I];
        for (o, row) in d.weights.iter().enumerate() {
            for (col, w) in cols.iter_mut().zip(row) {
                col[o] = *w;
            }
        }
        Self { cols }
    }

    /// Exactly [`Dense::affine`] of the layer these columns came from, with its `biases`:
    /// n_o = ((0 + w_o0 x_0) + w_o1 x_1 + …) + b_o, no FMA.
    #[inline]
    fn affine(&self, biases: &[T; O], x: &[T; I]) -> [T; O] {
        let mut n = [T::ZERO; O];
        for (col, xi) in self.cols.iter().zip(x) {
            for (n_o, w) in n.iter_mut().zip(col) {
                *n_o += *w * *xi;
            }
        }
        for (n_o, b) in n.iter_mut().zip(biases) {
            *n_o += *b;
        }
        n
    }
}

/// The DTNC network NI-10-10-3 (spec §7.1): logsig hidden layers, purelin output, with its input
/// scaling (spec §7.2). `NI` = 3 (raw angle, 183 parameters) or 4 (sin/cos, 193 parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mlp<T, const NI: usize> {
    l1: Dense<T, NI, HIDDEN>,
    l2: Dense<T, HIDDEN, HIDDEN>,
    l3: Dense<T, HIDDEN, OUTPUTS>,
    scaling: InputScaling<T>,
    /// The three weight matrices again, column-major, for [`Mlp::forward_full`] (always derived
    /// from `l1`, `l2`, `l3` by [`Mlp::assemble`]).
    c1: Columns<T, NI, HIDDEN>,
    c2: Columns<T, HIDDEN, HIDDEN>,
    c3: Columns<T, HIDDEN, OUTPUTS>,
}

/// The paper's 3-10-10-3 net with the raw angle input (spec §7.1).
pub type MlpRaw<T> = Mlp<T, 3>;
/// The 4-10-10-3 net with sin/cos angle inputs (spec §7.2).
pub type MlpSinCos<T> = Mlp<T, 4>;

impl<T: Real, const NI: usize> Mlp<T, NI> {
    /// Number of parameters: (NI·10 + 10) + (10·10 + 10) + (10·3 + 3) = 183 for NI = 3, 193 for 4.
    pub const N_PARAMS: usize = HIDDEN * NI + HIDDEN + HIDDEN * HIDDEN + HIDDEN + OUTPUTS * HIDDEN + OUTPUTS;

    /// Builds a net from its three layers; checks `NI` ∈ {3, 4}, finite weights and the scaling.
    pub fn new(
        l1: Dense<T, NI, HIDDEN>,
        l2: Dense<T, HIDDEN, HIDDEN>,
        l3: Dense<T, HIDDEN, OUTPUTS>,
        scaling: InputScaling<T>,
    ) -> Result<Self, WeightsError> {
        if AngleEncoding::for_inputs(NI).is_none() {
            return Err(WeightsError::UnsupportedInputs { inputs: NI });
        }
        scaling.validate()?;
        l1.check_finite(1)?;
        l2.check_finite(2)?;
        l3.check_finite(3)?;
        Ok(Self::assemble(l1, l2, l3, scaling))
    }

    /// The net of these (already validated) layers, with the column-major copies derived.
    fn assemble(
        l1: Dense<T, NI, HIDDEN>,
        l2: Dense<T, HIDDEN, HIDDEN>,
        l3: Dense<T, HIDDEN, OUTPUTS>,
        scaling: InputScaling<T>,
    ) -> Self {
        Self { c1: Columns::of(&l1), c2: Columns::of(&l2), c3: Columns::of(&l3), l1, l2, l3, scaling }
    }

    /// Builds a net from raw layer arrays trained elsewhere (e.g. PyTorch `nn.Linear` weights of
    /// shape (out, in)): `w1` 10×NI, `b1` 10, `w2` 10×10, `b2` 10, `w3` 3×10, `b3` 3. Every shape is
    /// checked and reported as [`WeightsError::Shape`].
    pub fn from_layers<R: AsRef<[f64]>>(
        w1: &[R],
        b1: &[f64],
        w2: &[R],
        b2: &[f64],
        w3: &[R],
        b3: &[f64],
        scaling: InputScaling<T>,
    ) -> Result<Self, WeightsError> {
        Self::new(
            Dense::from_slices(1, w1, b1)?,
            Dense::from_slices(2, w2, b2)?,
            Dense::from_slices(3, w3, b3)?,
            scaling,
        )
    }

    /// Deterministic initialisation (spec §7.1): one [`SplitMix64`] seeded with `seed`, exactly
    /// 10·NI + 100 + 30 draws (layer 1, 2, 3), computed in f64 and then rounded to `T`.
    pub fn init(scheme: InitScheme, seed: u64, scaling: InputScaling<T>) -> Result<Self, WeightsError> {
        let mut rng = SplitMix64::new(seed);
        let l1 = init_layer::<NI, HIDDEN>(scheme, &mut rng, 4.0, (-1.0, 1.0));
        let l2 = init_layer::<HIDDEN, HIDDEN>(scheme, &mut rng, 4.0, (0.0, 1.0));
        let l3 = init_layer::<HIDDEN, OUTPUTS>(scheme, &mut rng, 1.0, (0.0, 1.0));
        Self::new(l1.cast(), l2.cast(), l3.cast(), scaling)
    }

    /// Layer 1 (input → hidden 1, logsig).
    pub fn layer1(&self) -> &Dense<T, NI, HIDDEN> {
        &self.l1
    }
    /// Layer 2 (hidden 1 → hidden 2, logsig).
    pub fn layer2(&self) -> &Dense<T, HIDDEN, HIDDEN> {
        &self.l2
    }
    /// Layer 3 (hidden 2 → outputs, purelin).
    pub fn layer3(&self) -> &Dense<T, HIDDEN, OUTPUTS> {
        &self.l3
    }
    /// The input scaling stored with the weights (spec §7.2).
    pub fn scaling(&self) -> &InputScaling<T> {
        &self.scaling
    }
    /// The angle encoding implied by `NI`.
    pub fn encoding(&self) -> AngleEncoding {
        // `new` guarantees NI ∈ {3, 4}.
        AngleEncoding::for_inputs(NI).unwrap_or(AngleEncoding::Raw)
    }

    /// Visits every parameter in the canonical order (module doc).
    pub fn for_each_param(&self, mut f: impl FnMut(T)) {
        self.l1.weights.iter().flatten().chain(&self.l1.biases).for_each(|v| f(*v));
        self.l2.weights.iter().flatten().chain(&self.l2.biases).for_each(|v| f(*v));
        self.l3.weights.iter().flatten().chain(&self.l3.biases).for_each(|v| f(*v));
    }

    fn for_each_param_mut(&mut self, mut f: impl FnMut(&mut T)) {
        self.l1.weights.iter_mut().flatten().chain(self.l1.biases.iter_mut()).for_each(&mut f);
        self.l2.weights.iter_mut().flatten().chain(self.l2.biases.iter_mut()).for_each(&mut f);
        self.l3.weights.iter_mut().flatten().chain(self.l3.biases.iter_mut()).for_each(&mut f);
    }

    /// Writes the parameters in canonical order into `out` (length [`Self::N_PARAMS`]).
    pub fn write_params(&self, out: &mut [T]) -> Result<(), WeightsError> {
        if out.len() != Self::N_PARAMS {
            return Err(WeightsError::Shape {
                layer: 0,
                what: "parameters",
                expected: Self::N_PARAMS,
                found: out.len(),
            });
        }
        let mut it = out.iter_mut();
        self.for_each_param(|v| {
            if let Some(o) = it.next() {
                *o = v;
            }
        });
        Ok(())
    }

    /// A copy with the parameters replaced by `params` (canonical order, length
    /// [`Self::N_PARAMS`], all finite); the scaling is kept.
    pub fn with_params(&self, params: &[T]) -> Result<Self, WeightsError> {
        if params.len() != Self::N_PARAMS {
            return Err(WeightsError::Shape {
                layer: 0,
                what: "parameters",
                expected: Self::N_PARAMS,
                found: params.len(),
            });
        }
        let mut out = *self;
        let mut it = params.iter();
        out.for_each_param_mut(|v| {
            if let Some(p) = it.next() {
                *v = *p;
            }
        });
        Self::new(out.l1, out.l2, out.l3, out.scaling)
    }

    /// Converts to another scalar type, e.g. the f64-trained net to f32 for the MCU (each value
    /// rounded to nearest).
    pub fn cast<U: Real>(&self) -> Mlp<U, NI> {
        Mlp::assemble(self.l1.cast(), self.l2.cast(), self.l3.cast(), self.scaling.cast())
    }

    /// Hidden activations and outputs for normalised inputs `x` (used by training).
    ///
    /// Bit for bit `a1 = logsig(l1.affine(x))`, `a2 = logsig(l2.affine(a1))`, `y = l3.affine(a2)`
    /// neuron by neuron; the sums run over column-major copies of the weights (same order of
    /// accumulation per neuron) and the logsigs of a layer share one [`logsig_lanes`].
    #[inline]
    pub fn forward_full(&self, x: &[T; NI]) -> ([T; HIDDEN], [T; HIDDEN], [T; OUTPUTS]) {
        self.forward_full_with(x, Kernels::Libm)
    }

    /// [`Mlp::forward_full`] with the chosen f64 eˣ kernels of the logsigs.
    #[inline]
    pub fn forward_full_with(
        &self,
        x: &[T; NI],
        kernels: Kernels,
    ) -> ([T; HIDDEN], [T; HIDDEN], [T; OUTPUTS]) {
        let a1 = logsig_lanes_with(self.c1.affine(&self.l1.biases, x), kernels);
        let a2 = logsig_lanes_with(self.c2.affine(&self.l2.biases, &a1), kernels);
        let y = self.c3.affine(&self.l3.biases, &a2);
        (a1, a2, y)
    }

    /// [`Mlp::forward`] with the chosen f64 eˣ kernels of the logsigs (the `fast` scheme passes
    /// [`Kernels::Own`]).
    #[inline]
    pub fn forward_with(&self, x: [T; NI], kernels: Kernels) -> [T; OUTPUTS] {
        self.forward_full_with(&x, kernels).2
    }

    /// Network outputs y = W₃ logsig(W₂ logsig(W₁ x + b₁) + b₂) + b₃ for normalised inputs `x`
    /// (spec §7.1). Outputs estimate S_a, S_b, S_c ∈ {0, 1}.
    #[inline]
    pub fn forward(&self, x: [T; NI]) -> [T; OUTPUTS] {
        self.forward_full(&x).2
    }
}

/// Classification quality against binary labels (spec §7.2 data): counts of correct bits (each
/// output, i.e. each leg) and of fully correct output triples (switch states). An output or label
/// bit is 1 iff its value ≥ 0.5 (NaN → 0), the decision rule of spec §7.1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Accuracy {
    /// Number of samples compared.
    pub samples: u64,
    /// Number of correct leg bits (out of 3·samples).
    pub bits_correct: u64,
    /// Number of samples whose three legs are all correct.
    pub states_correct: u64,
}

impl Accuracy {
    /// Fraction of correct bits in [0, 1] (0 for no samples).
    pub fn bit_accuracy(&self) -> f64 {
        if self.samples == 0 { 0.0 } else { self.bits_correct as f64 / (3 * self.samples) as f64 }
    }
    /// Fraction of correct switch states in [0, 1] (0 for no samples).
    pub fn state_accuracy(&self) -> f64 {
        if self.samples == 0 { 0.0 } else { self.states_correct as f64 / self.samples as f64 }
    }
}

/// Bit and switch-state accuracy of `net` on normalised inputs `x` against labels `y` (pairs
/// beyond the shorter slice are ignored).
pub fn accuracy<T: Real, const NI: usize>(net: &Mlp<T, NI>, x: &[[T; NI]], y: &[[T; OUTPUTS]]) -> Accuracy {
    let mut acc = Accuracy::default();
    for (xi, yi) in x.iter().zip(y) {
        let out = net.forward(*xi);
        let correct = out.iter().zip(yi).filter(|(o, t)| (**o >= T::HALF) == (**t >= T::HALF)).count();
        acc.samples += 1;
        acc.bits_correct += correct as u64;
        if correct == OUTPUTS {
            acc.states_correct += 1;
        }
    }
    acc
}

/// Mean squared error (spec Eq. 29) over all samples and outputs: Σ (y − t)² / (3N), summed
/// sample by sample, outputs in order, in f64. 0 for no samples.
pub fn mse<T: Real, const NI: usize>(net: &Mlp<T, NI>, x: &[[T; NI]], y: &[[T; OUTPUTS]]) -> f64 {
    let mut sse = 0.0;
    let mut n = 0usize;
    for (xi, ti) in x.iter().zip(y) {
        let out = net.forward(*xi);
        for (o, t) in out.iter().zip(ti) {
            let e = o.to_f64() - t.to_f64();
            sse += e * e;
        }
        n += 1;
    }
    if n == 0 { 0.0 } else { sse / (OUTPUTS * n) as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_net() -> Mlp<f64, 3> {
        Mlp::init(InitScheme::NguyenWidrow, 3, InputScaling::default()).unwrap()
    }

    #[test]
    fn parameter_counts_of_spec_7_1() {
        assert_eq!(Mlp::<f64, 3>::N_PARAMS, 183);
        assert_eq!(Mlp::<f32, 4>::N_PARAMS, 193);
    }

    #[test]
    fn params_round_trip_through_flat_vector() {
        let net = small_net();
        let mut p = [0.0; 183];
        net.write_params(&mut p).unwrap();
        assert_eq!(p[0], net.layer1().weights[0][0]);
        assert_eq!(p[30], net.layer1().biases[0]);
        assert_eq!(p[40], net.layer2().weights[0][0]);
        assert_eq!(p[182], net.layer3().biases[2]);
        assert_eq!(net.with_params(&p).unwrap(), net);
        assert!(matches!(net.with_params(&p[..10]), Err(WeightsError::Shape { found: 10, .. })));
    }

    #[test]
    fn unsupported_input_count_is_rejected() {
        let r = Mlp::<f64, 5>::init(InitScheme::Xavier, 1, InputScaling::default());
        assert_eq!(r.unwrap_err(), WeightsError::UnsupportedInputs { inputs: 5 });
        let bad = InputScaling { h_torque_nm: 0.0, h_flux_wb: 0.002 };
        assert!(matches!(
            Mlp::<f64, 3>::init(InitScheme::Xavier, 1, bad),
            Err(WeightsError::Scaling { field: "h_torque_nm", .. })
        ));
    }

    /// The forward pass as it was written before the lane form: row-major sums and scalar logsig.
    fn reference_forward<T: Real, const NI: usize>(
        net: &Mlp<T, NI>,
        x: &[T; NI],
    ) -> ([T; HIDDEN], [T; HIDDEN], [T; OUTPUTS]) {
        let a1 = net.layer1().affine(x).map(logsig);
        let a2 = net.layer2().affine(&a1).map(logsig);
        (a1, a2, net.layer3().affine(&a2))
    }

    fn same_bits<T: Real, const N: usize>(a: &[T; N], b: &[T; N]) -> bool {
        a.iter().zip(b).all(|(p, q)| p.to_f64().to_bits() == q.to_f64().to_bits())
    }

    /// `forward_full` gives exactly the bits of the reference, in f64 and f32, for both encodings,
    /// ordinary inputs and inputs far outside the normalised range (saturated logsigs, exp
    /// overflow/underflow lanes, NaN).
    fn check_forward_bits<T: Real, const NI: usize>(seed: u64) {
        let mut g = SplitMix64::new(seed);
        for scheme in [InitScheme::NguyenWidrow, InitScheme::Xavier] {
            let net = Mlp::<f64, NI>::init(scheme, seed, InputScaling::default()).unwrap().cast::<T>();
            for n in 0..20_000 {
                let scale = match n % 4 {
                    0 => 1.0,
                    1 => 30.0,
                    2 => 1e3,
                    _ => 1e-12,
                };
                let mut x = [T::ZERO; NI];
                for v in x.iter_mut() {
                    *v = T::from_f64(scale * g.next_symmetric());
                }
                if n % 1000 == 999 {
                    x[0] = T::from_f64(f64::NAN);
                }
                let (a1, a2, y) = net.forward_full(&x);
                let (r1, r2, ry) = reference_forward(&net, &x);
                assert!(same_bits(&a1, &r1) && same_bits(&a2, &r2) && same_bits(&y, &ry), "{x:?}");
            }
        }
    }

    #[test]
    fn forward_is_bit_identical_to_scalar_reference() {
        check_forward_bits::<f64, 3>(11);
        check_forward_bits::<f64, 4>(12);
        check_forward_bits::<f32, 3>(13);
        check_forward_bits::<f32, 4>(14);
    }

    /// The `fast` scheme's logsig (own eˣ): other bits than libm's in f64, within a few ulp of
    /// them (each eˣ ≤ 1 ulp of the correctly rounded value; the division and 1 + e add at most one
    /// rounding each); the same bits in f32 (the controller's f32 path is pinned).
    #[test]
    fn own_kernel_logsig_differs_in_bits_but_not_in_value() {
        let mut g = SplitMix64::new(7);
        let mut differ = 0;
        for _ in 0..20_000 {
            let n: [f64; HIDDEN] = core::array::from_fn(|_| 40.0 * g.next_symmetric());
            let (a, b) = (logsig_lanes(n), logsig_lanes_with(n, Kernels::Own));
            for (x, y) in a.iter().zip(&b) {
                differ += (x.to_bits() != y.to_bits()) as u32;
                assert!((x - y).abs() <= 4.0 * f64::EPSILON * x.abs(), "{x:e} vs {y:e}");
            }
            let nf = n.map(|v| v as f32);
            assert!(same_bits(&logsig_lanes(nf), &logsig_lanes_with(nf, Kernels::Own)));
        }
        assert!(differ > 1000, "the own kernel is not in use ({differ} differing lanes)");
    }

    #[test]
    fn logsig_lanes_matches_logsig() {
        let mut g = SplitMix64::new(99);
        for _ in 0..20_000 {
            let mut n = [0.0f64; HIDDEN];
            for v in n.iter_mut() {
                *v = 800.0 * g.next_symmetric() * g.next_f64() * g.next_f64();
            }
            assert!(same_bits(&logsig_lanes(n), &n.map(logsig)), "{n:?}");
            let nf = n.map(|v| v as f32);
            assert!(same_bits(&logsig_lanes(nf), &nf.map(logsig)), "{nf:?}");
        }
        let specials =
            [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 710.0, -710.0, 746.0, -746.0, 1e-300];
        assert!(same_bits(&logsig_lanes(specials), &specials.map(logsig)));
        let specials = specials.map(|v| v as f32);
        assert!(same_bits(&logsig_lanes(specials), &specials.map(logsig)));
    }
}
