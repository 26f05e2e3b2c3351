//! Levenberg–Marquardt training of the DTNC net (spec motor-control §7.1), MATLAB `trainlm`
//! semantics, f64, bit-reproducible.
//!
//! One epoch:
//! 1. stop checks, in this order: MSE ≤ goal, epoch = max epochs, ‖∇SSE‖ ≤ min_grad, μ ≥ μ_max,
//!    validation failures ≥ max_fail;
//! 2. with e = y − t and J = ∂e/∂w (one row per sample and output, 3N rows, columns in the
//!    canonical parameter order), solve (JᵀJ + μI) Δw = −Jᵀe by Cholesky, try w + Δw: if the
//!    training MSE decreases the step is accepted and μ ← max(μ·μ_dec, 1e-20); otherwise
//!    μ ← μ·μ_inc and the solve is retried while μ ≤ μ_max;
//! 3. validation: a new best validation MSE resets the failure count, a larger one increments it,
//!    an equal one leaves it (MATLAB `trainlm`). The network returned is the best-validation one.
//!
//! Determinism: JᵀJ (upper triangle) and Jᵀe are accumulated sample by sample, output by output,
//! in one fixed loop order; the Cholesky factorisation and both triangular solves are plain loops
//! with sequential sums. No BLAS, no threads, no FMA (Rust never contracts `a * b + c`), so the
//! result is the same bits on every x86-64/AArch64 machine. The element-wise JᵀJ update may be
//! auto-vectorised, which does not change any rounding.
//!
//! Why not nalgebra's Cholesky (tried with nalgebra 0.35, `Cholesky::new` + `solve_mut` on a
//! `DMatrix`): its factorisation (left-looking, column axpy updates, so every L_ij subtracts the
//! products L_ik·L_jk in k order) and its forward substitution perform exactly the operations of
//! the loops below and give the same bits, but its back substitution Lᵀ Δw = z forms each
//! Σ_k L_ki Δw_k with `dotc`, which accumulates in eight interleaved partial sums (k mod 8) added
//! at the end, and subtracts that sum once, where the loops below subtract each product in turn.
//! The steps then differ in the last bits (444 of 549 components on a random 183-parameter
//! system, relative difference ≤ 1.1·10⁻¹⁴), and a full retraining no longer reproduces the
//! committed networks (`models/dtnc-raw.json`: weights differ from the 9th digit on, content hash
//! 99b35620… instead of 9eb84ee8…).

use crate::mlp::{HIDDEN, Mlp, OUTPUTS, mse};
use crate::settings::{EpochReport, LmSettings, StopReason, TrainError, TrainReport};
use numerics::Real;
use std::vec;
use std::vec::Vec;

/// Column offsets of the parameter blocks in the canonical order.
#[derive(Clone, Copy)]
struct Layout {
    b1: usize,
    w2: usize,
    b2: usize,
    w3: usize,
    b3: usize,
    n: usize,
}

impl Layout {
    const fn new(ni: usize) -> Self {
        let b1 = HIDDEN * ni;
        let w2 = b1 + HIDDEN;
        let b2 = w2 + HIDDEN * HIDDEN;
        let w3 = b2 + HIDDEN;
        let b3 = w3 + OUTPUTS * HIDDEN;
        Self { b1, w2, b2, w3, b3, n: b3 + OUTPUTS }
    }
}

/// Fills `rows[k]` with ∂y_k/∂w (k = S_a, S_b, S_c) at input `x`; returns y. Back-propagation:
/// δ₂ⱼ = w₃ₖⱼ a₂ⱼ(1 − a₂ⱼ), δ₁ᵢ = a₁ᵢ(1 − a₁ᵢ) Σⱼ w₂ⱼᵢ δ₂ⱼ.
fn jacobian_into<const NI: usize>(
    net: &Mlp<f64, NI>,
    lay: Layout,
    x: &[f64; NI],
    k: usize,
    a1: &[f64; HIDDEN],
    a2: &[f64; HIDDEN],
    row: &mut [f64],
) {
    let w2 = &net.layer2().weights;
    let w3 = &net.layer3().weights[k];
    let mut d2 = [0.0; HIDDEN];
    for ((d, w), a) in d2.iter_mut().zip(w3).zip(a2) {
        *d = *w * (*a * (1.0 - *a));
    }
    let mut d1 = [0.0; HIDDEN];
    for (i, (d, a)) in d1.iter_mut().zip(a1).enumerate() {
        let mut s = 0.0;
        for (wrow, dj) in w2.iter().zip(&d2) {
            s += wrow[i] * *dj;
        }
        *d = *a * (1.0 - *a) * s;
    }
    for (i, d) in d1.iter().enumerate() {
        for (m, xm) in x.iter().enumerate() {
            row[i * NI + m] = *d * *xm;
        }
        row[lay.b1 + i] = *d;
    }
    for (j, d) in d2.iter().enumerate() {
        for (i, ai) in a1.iter().enumerate() {
            row[lay.w2 + j * HIDDEN + i] = *d * *ai;
        }
        row[lay.b2 + j] = *d;
    }
    for kk in 0..OUTPUTS {
        let on = kk == k;
        for (j, aj) in a2.iter().enumerate() {
            row[lay.w3 + kk * HIDDEN + j] = if on { *aj } else { 0.0 };
        }
        row[lay.b3 + kk] = if on { 1.0 } else { 0.0 };
    }
}

/// ∂y_k/∂w for k = 0, 1, 2 at normalised input `x`, columns in the canonical parameter order
/// (see [`crate::mlp`]); also returns y. For diagnostics and tests; training accumulates the same
/// rows without storing them.
pub fn jacobian<const NI: usize>(net: &Mlp<f64, NI>, x: &[f64; NI]) -> ([f64; OUTPUTS], [Vec<f64>; OUTPUTS]) {
    let lay = Layout::new(NI);
    let (a1, a2, y) = net.forward_full(x);
    let rows = [0, 1, 2].map(|k| {
        let mut r = vec![0.0; lay.n];
        jacobian_into(net, lay, x, k, &a1, &a2, &mut r);
        r
    });
    (y, rows)
}

/// Scratch buffers of one training run (n = parameter count).
struct Work {
    n: usize,
    jj: Vec<f64>,
    g: Vec<f64>,
    row: Vec<f64>,
    chol: Vec<f64>,
    z: Vec<f64>,
    step: Vec<f64>,
    w: Vec<f64>,
    w_try: Vec<f64>,
}

impl Work {
    fn new(n: usize) -> Self {
        Self {
            n,
            jj: vec![0.0; n * n],
            g: vec![0.0; n],
            row: vec![0.0; n],
            chol: vec![0.0; n * n],
            z: vec![0.0; n],
            step: vec![0.0; n],
            w: vec![0.0; n],
            w_try: vec![0.0; n],
        }
    }

    /// JᵀJ (upper triangle, row-major `jj[p·n + q]`, q ≥ p) and g = Jᵀe over the training set.
    /// Returns ‖∇SSE‖ = 2‖g‖.
    fn accumulate<const NI: usize>(
        &mut self,
        net: &Mlp<f64, NI>,
        xs: &[[f64; NI]],
        ts: &[[f64; OUTPUTS]],
    ) -> f64 {
        let n = self.n;
        let lay = Layout::new(NI);
        self.jj.fill(0.0);
        self.g.fill(0.0);
        for (x, t) in xs.iter().zip(ts) {
            let (a1, a2, y) = net.forward_full(x);
            for k in 0..OUTPUTS {
                jacobian_into(net, lay, x, k, &a1, &a2, &mut self.row);
                let e = y[k] - t[k];
                let row = &self.row;
                for p in 0..n {
                    let rp = row[p];
                    // Skipping exact zeros changes no bit: the sums never hold −0.
                    if rp == 0.0 {
                        continue;
                    }
                    self.g[p] += rp * e;
                    let dst = &mut self.jj[p * n + p..p * n + n];
                    for (d, rq) in dst.iter_mut().zip(&row[p..]) {
                        *d += rp * *rq;
                    }
                }
            }
        }
        let mut ss = 0.0;
        for gp in &self.g {
            ss += *gp * *gp;
        }
        2.0 * Real::sqrt(ss)
    }

    /// Solves (JᵀJ + μI) Δw = −g into `self.step`; false if the matrix is not positive definite
    /// (or not finite) in floating point.
    fn solve(&mut self, mu: f64) -> bool {
        let n = self.n;
        let (a, l) = (&self.jj, &mut self.chol);
        // Cholesky A = L Lᵀ, L lower, row-major `l[i·n + j]`, j ≤ i; A[i][j] (j ≤ i) = jj[j·n + i].
        for j in 0..n {
            let mut s = a[j * n + j] + mu;
            for k in 0..j {
                s -= l[j * n + k] * l[j * n + k];
            }
            if !(s > 0.0 && s.is_finite()) {
                return false;
            }
            let d = Real::sqrt(s);
            l[j * n + j] = d;
            for i in j + 1..n {
                let mut s = a[j * n + i];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = s / d;
            }
        }
        // L z = −g.
        for i in 0..n {
            let mut s = -self.g[i];
            for k in 0..i {
                s -= l[i * n + k] * self.z[k];
            }
            self.z[i] = s / l[i * n + i];
        }
        // Lᵀ Δw = z.
        for i in (0..n).rev() {
            let mut s = self.z[i];
            for k in i + 1..n {
                s -= l[k * n + i] * self.step[k];
            }
            self.step[i] = s / l[i * n + i];
        }
        self.step.iter().all(|v| v.is_finite())
    }
}

fn check_set<const NI: usize>(
    set: &'static str,
    what: [&'static str; 2],
    x: &[[f64; NI]],
    y: &[[f64; OUTPUTS]],
) -> Result<(), TrainError> {
    if x.len() != y.len() {
        return Err(TrainError::LengthMismatch { set, inputs: x.len(), targets: y.len() });
    }
    for (sample, (xi, yi)) in x.iter().zip(y).enumerate() {
        if !xi.iter().all(|v| v.is_finite()) {
            return Err(TrainError::NonFinite { what: what[0], sample });
        }
        if !yi.iter().all(|v| v.is_finite()) {
            return Err(TrainError::NonFinite { what: what[1], sample });
        }
    }
    Ok(())
}

/// Trains a fresh net, initialised by `settings.init` from `settings.seed` (see
/// [`Mlp::init`]), on normalised inputs `train_x` (encoded with `settings.scaling`, e.g. by
/// `dtc::dtnc::encode`) and targets `train_y` (leg states 0/1), with early stopping on
/// `val_x`/`val_y` (may be empty: no validation stop). `progress` sees every epoch, epoch 0 first.
/// Returns the best-validation network and the full record (spec §7.1).
pub fn train_lm<const NI: usize>(
    train_x: &[[f64; NI]],
    train_y: &[[f64; OUTPUTS]],
    val_x: &[[f64; NI]],
    val_y: &[[f64; OUTPUTS]],
    settings: &LmSettings,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<(Mlp<f64, NI>, TrainReport), TrainError> {
    settings.validate()?;
    let net = Mlp::<f64, NI>::init(settings.init, settings.seed, settings.scaling)?;
    train_lm_from(net, train_x, train_y, val_x, val_y, settings, progress)
}

/// As [`train_lm`], starting from `initial` (its scaling is kept; `settings.seed`, `init` and
/// `scaling` are not used).
pub fn train_lm_from<const NI: usize>(
    initial: Mlp<f64, NI>,
    train_x: &[[f64; NI]],
    train_y: &[[f64; OUTPUTS]],
    val_x: &[[f64; NI]],
    val_y: &[[f64; OUTPUTS]],
    settings: &LmSettings,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<(Mlp<f64, NI>, TrainReport), TrainError> {
    settings.validate()?;
    check_set("training", ["training inputs", "training targets"], train_x, train_y)?;
    check_set("validation", ["validation inputs", "validation targets"], val_x, val_y)?;
    if train_x.is_empty() {
        return Err(TrainError::EmptyTrainingSet);
    }
    let has_val = !val_x.is_empty();
    let n = Mlp::<f64, NI>::N_PARAMS;
    let mut wk = Work::new(n);
    let mut net = initial;
    net.write_params(&mut wk.w)?;

    let mut mu = settings.mu_init;
    let mut perf = mse(&net, train_x, train_y);
    let mut gradient = wk.accumulate(&net, train_x, train_y);
    let val_of = |m: &Mlp<f64, NI>| if has_val { Some(mse(m, val_x, val_y)) } else { None };
    let mut vperf = val_of(&net);
    let mut best = (net, vperf, 0u32);
    let mut val_fail = 0u32;

    let first = EpochReport {
        epoch: 0,
        train_mse: perf,
        val_mse: vperf,
        mu,
        gradient,
        val_fail,
        accepted: false,
        trials: 0,
    };
    progress(&first);
    let mut history = vec![first];

    let mut epoch = 0u32;
    let stop = loop {
        if perf <= settings.goal_mse {
            break StopReason::GoalMet;
        } else if epoch >= settings.epochs {
            break StopReason::MaxEpochs;
        } else if gradient <= settings.min_grad {
            break StopReason::MinGradient;
        } else if mu >= settings.mu_max {
            break StopReason::MaxMu;
        } else if has_val && val_fail >= settings.max_fail {
            break StopReason::ValidationStop;
        }

        let mut accepted = false;
        let mut trials = 0u32;
        while mu <= settings.mu_max {
            trials += 1;
            if wk.solve(mu) {
                for ((t, w), d) in wk.w_try.iter_mut().zip(&wk.w).zip(&wk.step) {
                    *t = *w + *d;
                }
                if let Ok(candidate) = net.with_params(&wk.w_try) {
                    let perf2 = mse(&candidate, train_x, train_y);
                    if perf2 < perf {
                        net = candidate;
                        perf = perf2;
                        core::mem::swap(&mut wk.w, &mut wk.w_try);
                        mu = (mu * settings.mu_dec).max(1e-20);
                        accepted = true;
                        break;
                    }
                }
            }
            mu *= settings.mu_inc;
        }
        epoch += 1;
        if accepted {
            gradient = wk.accumulate(&net, train_x, train_y);
            vperf = val_of(&net);
        }
        match (vperf, best.1) {
            (Some(v), Some(b)) if v < b => {
                best = (net, vperf, epoch);
                val_fail = 0;
            }
            (Some(v), Some(b)) if v > b => val_fail += 1,
            (Some(_), _) => {}
            (None, _) => best = (net, None, epoch),
        }
        let rep =
            EpochReport { epoch, train_mse: perf, val_mse: vperf, mu, gradient, val_fail, accepted, trials };
        progress(&rep);
        history.push(rep);
    };

    let report = TrainReport { epochs: epoch, best_epoch: best.2, stop, history };
    Ok((best.0, report))
}

/// Splits a data set deterministically (spec §7.2): sample i goes to validation iff
/// i mod `every` = `every` − 1 (every 7th sample for `every` = 7), else to training. `every` < 2
/// puts everything in training. Returns (train_x, train_y, val_x, val_y).
#[allow(clippy::type_complexity)]
pub fn split_every_nth<const NI: usize>(
    x: &[[f64; NI]],
    y: &[[f64; OUTPUTS]],
    every: usize,
) -> (Vec<[f64; NI]>, Vec<[f64; OUTPUTS]>, Vec<[f64; NI]>, Vec<[f64; OUTPUTS]>) {
    let (mut tx, mut ty, mut vx, mut vy) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, (xi, yi)) in x.iter().zip(y).enumerate() {
        if every >= 2 && i % every == every - 1 {
            vx.push(*xi);
            vy.push(*yi);
        } else {
            tx.push(*xi);
            ty.push(*yi);
        }
    }
    (tx, ty, vx, vy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_matches_parameter_count() {
        assert_eq!(Layout::new(3).n, 183);
        assert_eq!(Layout::new(4).n, 193);
    }

    #[test]
    fn cholesky_solves_a_small_spd_system() {
        // A = [[4, 2], [2, 3]] + μI with μ = 0, g = −[2, 1] → Δ = A⁻¹[2, 1] = [0.5, 0].
        let mut wk = Work::new(2);
        wk.jj = vec![4.0, 2.0, f64::NAN, 3.0]; // lower triangle unused
        wk.g = vec![-2.0, -1.0];
        assert!(wk.solve(0.0));
        assert!((wk.step[0] - 0.5).abs() < 1e-15 && wk.step[1].abs() < 1e-15);
        wk.jj = vec![-1.0, 0.0, 0.0, 1.0];
        assert!(!wk.solve(0.0));
    }
}
