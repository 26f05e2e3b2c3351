//! Magnetic saturation from flux maps (`[motor] model = "flux_map"`, off by default).
//!
//! A flux map gives the rotor-frame stator flux ψ_d(i_d, i_q), ψ_q(i_d, i_q) [Wb] on a rectangular
//! grid of currents [A], as FEA tools export it (CSV format: `docs/SATURATION.md`,
//! [`FluxMap::from_csv_str`]). The plant keeps the flux as its state (spec motor-control §1.1,
//! dψ/dt = v − R_s i + ω_e (ψ_q, −ψ_d)) and needs the inverse map i(ψ).
//!
//! **Co-energy interpolant.** A physical map derives from a magnetic co-energy W'(i) [Wb·A; the
//! machine's co-energy is (3/2)W' [J] in the amplitude-invariant frame]: ψ = ∇W', so
//! ∂ψ_d/∂i_q = ∂ψ_q/∂i_d (reciprocity). The
//! map is interpolated through W' itself: a bicubic Hermite patch per grid cell whose node data are
//! W' (integrated from the samples), ∂W'/∂i_d = ψ_d and ∂W'/∂i_q = ψ_q (the samples, matched exactly
//! at the nodes) and ∂²W'/∂i_d∂i_q (the mean of the two finite-difference estimates of the mutual
//! incremental inductance). The interpolated flux ψ = ∇W' is continuous, reciprocal by
//! construction, and its incremental inductance matrix (the Hessian of W') symmetric, so the
//! stored magnetic energy W(ψ) = (3/2)(ψ·i − W'(i)) is a state function and the plant's energy
//! balance closes ((3/2) i·dψ/dt = dW/dt). A map with constant inductances (W' quadratic) is
//! reproduced exactly.
//!
//! **Validation on load** ([`FluxMap::from_samples`]): every value finite; the points a complete
//! rectangular grid (every (i_d, i_q) of the two axes exactly once, ≥ 3 per axis); ψ_d strictly
//! increasing in i_d along every row and ψ_q in i_q along every column; every cell's discrete
//! incremental-inductance matrix with a positive determinant and the interpolant's Hessian positive
//! definite at every node and cell centre (the map is invertible); and **reciprocity**: around each
//! cell the loop integral ∮ψ·di (trapezoidal edges) equals ∬(∂ψ_q/∂i_d − ∂ψ_d/∂i_q) di_d di_q,
//! which is zero for a reciprocal map and otherwise the energy (3/2)∮ψ·di [J] that one current cycle
//! around the cell would create. Its worst cell is reported ([`Reciprocity`]); the map is refused
//! above [`RECIPROCITY_ERROR`] (relative to the cell's incremental inductance), or when its
//! non-reciprocity bends the interpolant out of positive definiteness (a global rotational error
//! does that from ~0.5 %: no potential fits such samples), and the caller should warn above
//! [`RECIPROCITY_WARN`]. Node co-energies are the least-squares fit to every grid edge's integral,
//! so a local mismatch (noise in an FEA export) stays local.
//!
//! **Inverse** ([`FluxMap::current`]): Newton on ∇W'(i) = ψ with the Hessian as Jacobian, a fixed
//! [`NEWTON_ITERATIONS`] from the map's linearisation at zero current: no data-dependent exit, so
//! the same bits on every platform. Outside the grid the edge cells' polynomials continue (still a
//! potential, so the energy stays consistent); a run should keep its currents inside the map
//! ([`FluxMap::contains`]).
//!
//! Only IEEE-754 `+ − × ÷` and comparisons here, plus the gateway's sin/cos/√ in the MTPA search.

use crate::frames::Dq;
use crate::math::Real;
use crate::plant::Magnetics;
use alloc::vec::Vec;
use core::fmt;

/// Newton iterations of the inverse map (fixed; measured to reach the rounding level over the
/// whole grid of the shipped saturated map, `tests` below).
pub const NEWTON_ITERATIONS: usize = 10;
/// Relative reciprocity mismatch above which a map is refused ([`Reciprocity::relative`]).
pub const RECIPROCITY_ERROR: f64 = 5e-2;
/// Relative reciprocity mismatch above which a caller should warn (a smooth reciprocal map measures
/// its discretisation error alone: 1.8e-3 for the shipped 20 A grid of the Table 1 machine).
pub const RECIPROCITY_WARN: f64 = 5e-3;

/// A flux-map CSV or grid was refused (every variant names where).
#[derive(Clone, Debug, PartialEq)]
pub enum FluxMapError {
    /// A CSV line could not be read: `line` (1-based) and what is wrong.
    Csv {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        detail: &'static str,
    },
    /// The CSV header lacks a required column.
    MissingColumn(&'static str),
    /// A value is NaN or infinite (sample index, 0-based, and column).
    NotFinite {
        /// Sample index (0-based, in input order).
        sample: usize,
        /// Column name.
        column: &'static str,
    },
    /// An axis has fewer than 3 distinct values.
    TooFewPoints {
        /// `i_d_a` or `i_q_a`.
        axis: &'static str,
        /// Distinct values found.
        n: usize,
    },
    /// Two distinct axis values closer than 1e-9 of the axis span (a rounding artefact).
    AxisSpacing {
        /// `i_d_a` or `i_q_a`.
        axis: &'static str,
        /// The smaller of the two values [A].
        at_a: f64,
    },
    /// The points are not a complete rectangular grid: the point (i_d, i_q) [A] is missing or twice.
    NotRectangular {
        /// i_d of the offending grid point [A].
        i_d_a: f64,
        /// i_q of the offending grid point [A].
        i_q_a: f64,
        /// `missing` or `duplicate`.
        what: &'static str,
    },
    /// ψ_d does not increase with i_d (or ψ_q with i_q) between (i_d, i_q) and the next point.
    NotMonotone {
        /// `psi_d_wb` (along i_d) or `psi_q_wb` (along i_q).
        column: &'static str,
        /// i_d of the first point [A].
        i_d_a: f64,
        /// i_q of the first point [A].
        i_q_a: f64,
    },
    /// The map is not invertible near (i_d, i_q) [A]: the incremental inductance matrix is not
    /// positive definite there.
    NotInvertible {
        /// i_d [A].
        i_d_a: f64,
        /// i_q [A].
        i_q_a: f64,
    },
    /// The map is not reciprocal (∂ψ_d/∂i_q ≠ ∂ψ_q/∂i_d) beyond [`RECIPROCITY_ERROR`].
    NotReciprocal(Reciprocity),
}

impl fmt::Display for FluxMapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Csv { line, detail } => write!(f, "line {line}: {detail}"),
            Self::MissingColumn(c) => write!(f, "the header has no `{c}` column"),
            Self::NotFinite { sample, column } => write!(f, "sample {sample}: `{column}` is not finite"),
            Self::TooFewPoints { axis, n } => write!(f, "axis `{axis}` has {n} distinct values, needs >= 3"),
            Self::AxisSpacing { axis, at_a } => {
                write!(f, "axis `{axis}` has two values closer than 1e-9 of its span at {at_a} A")
            }
            Self::NotRectangular { i_d_a, i_q_a, what } => {
                write!(f, "not a rectangular grid: point (i_d, i_q) = ({i_d_a}, {i_q_a}) A is {what}")
            }
            Self::NotMonotone { column, i_d_a, i_q_a } => {
                let axis = if *column == "psi_d_wb" { "i_d" } else { "i_q" };
                write!(
                    f,
                    "`{column}` does not increase with {axis} after (i_d, i_q) = ({i_d_a}, {i_q_a}) A: \
                     the map cannot be inverted"
                )
            }
            Self::NotInvertible { i_d_a, i_q_a } => write!(
                f,
                "the incremental inductance matrix is not positive definite near (i_d, i_q) = \
                 ({i_d_a}, {i_q_a}) A: the map cannot be inverted"
            ),
            Self::NotReciprocal(r) => {
                write!(f, "the map is not reciprocal (dpsi_d/di_q != dpsi_q/di_d): {r}")
            }
        }
    }
}

/// The reciprocity check's worst cell (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reciprocity {
    /// The cell's i_d range [A].
    pub cell_i_d_a: [f64; 2],
    /// The cell's i_q range [A].
    pub cell_i_q_a: [f64; 2],
    /// Mean curl over the cell ∂ψ_q/∂i_d − ∂ψ_d/∂i_q = ∮ψ·di / area [H].
    pub mismatch_h: f64,
    /// |mismatch| over the cell's mean self incremental inductance (L_dd + L_qq)/2 [–].
    pub relative: f64,
    /// Energy one current cycle around the cell would create, (3/2)∮ψ·di [J] (counter-clockwise
    /// in the (i_d, i_q) plane).
    pub loop_energy_j: f64,
}

impl fmt::Display for Reciprocity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "worst cell i_d in [{}, {}] A, i_q in [{}, {}] A: curl {:.3e} H ({:.2e} of its incremental \
             inductance), {:.3e} J created per current loop around it",
            self.cell_i_d_a[0],
            self.cell_i_d_a[1],
            self.cell_i_q_a[0],
            self.cell_i_q_a[1],
            self.mismatch_h,
            self.relative,
            self.loop_energy_j
        )
    }
}

/// W' and its first and second derivatives at one current (the interpolant).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CoEnergy {
    /// Co-energy W' [Wb·A] (module docs; up to a constant, ≈ 0 at the grid's first corner).
    pub w: f64,
    /// ψ = ∇W' [Wb].
    pub psi: Dq<f64>,
    /// ∂ψ_d/∂i_d [H].
    pub l_dd: f64,
    /// ∂ψ_q/∂i_q [H].
    pub l_qq: f64,
    /// ∂ψ_d/∂i_q = ∂ψ_q/∂i_d [H].
    pub l_dq: f64,
}

/// One maximum-torque-per-ampere point of a map ([`FluxMap::mtpa`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MtpaPoint {
    /// Current magnitude |i| [A].
    pub current_a: f64,
    /// Current angle β from +d [rad].
    pub beta_rad: f64,
    /// The currents [A].
    pub i: Dq<f64>,
    /// Torque T_e = (3/2) p (ψ_d i_q − ψ_q i_d) [N·m].
    pub torque_nm: f64,
    /// Flux magnitude |ψ| [Wb].
    pub flux_wb: f64,
}

/// A validated flux map with its co-energy interpolant (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct FluxMap {
    id: Vec<f64>,
    iq: Vec<f64>,
    /// Samples, node (a, b) at `b * n_d + a` (a along i_d).
    psi_d: Vec<f64>,
    psi_q: Vec<f64>,
    /// Per cell (a, b) at `b * (n_d − 1) + a`: the 16 Hermite coefficients `c[4·x + y]`, x over
    /// (W' or ∂_d at the left node, at the right node) and y likewise in i_q (scaled by the cell size).
    cells: Vec<[f64; 16]>,
    /// 1/h [1/A] of every i_d and i_q cell (the chain rule of ∂/∂i = (1/h) ∂/∂t), computed once.
    inv_hd: Vec<f64>,
    inv_hq: Vec<f64>,
    reciprocity: Reciprocity,
    /// The linearisation the Newton start uses: current i₀ [A], ψ(i₀) [Wb] and the inverse Hessian.
    i0: Dq<f64>,
    psi0: Dq<f64>,
    inv_h0: [f64; 3],
}

/// CSV column names (module docs, `docs/SATURATION.md`).
pub const COLUMNS: [&str; 4] = ["i_d_a", "i_q_a", "psi_d_wb", "psi_q_wb"];

impl FluxMap {
    /// Reads a flux-map CSV: a header naming at least the [`COLUMNS`] (any order, other columns
    /// ignored, names trimmed), then one numeric row per grid point in any order; blank lines and
    /// lines starting with `#` are skipped. Validated as [`Self::from_samples`].
    pub fn from_csv_str(text: &str) -> Result<Self, FluxMapError> {
        let mut cols: Option<[usize; 4]> = None;
        let mut ncols = 0;
        let mut samples = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            match cols {
                None => {
                    let names: Vec<&str> = line.split(',').map(|s| s.trim().trim_matches('"')).collect();
                    let mut idx = [0usize; 4];
                    for (j, want) in COLUMNS.iter().enumerate() {
                        idx[j] =
                            names.iter().position(|n| n == want).ok_or(FluxMapError::MissingColumn(want))?;
                    }
                    ncols = names.len();
                    cols = Some(idx);
                }
                Some(idx) => {
                    let mut vals = [0.0f64; 4];
                    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
                    if fields.len() != ncols {
                        return Err(FluxMapError::Csv { line: k + 1, detail: "wrong number of fields" });
                    }
                    for (j, &c) in idx.iter().enumerate() {
                        vals[j] = fields[c].parse::<f64>().map_err(|_| FluxMapError::Csv {
                            line: k + 1,
                            detail: "a field is not a number",
                        })?;
                    }
                    samples.push(vals);
                }
            }
        }
        if cols.is_none() {
            return Err(FluxMapError::Csv { line: 1, detail: "no header line" });
        }
        Self::from_samples(&samples)
    }

    /// Builds and validates a map from samples `[i_d [A], i_q [A], ψ_d [Wb], ψ_q [Wb]]` in any
    /// order (module docs for the checks).
    pub fn from_samples(samples: &[[f64; 4]]) -> Result<Self, FluxMapError> {
        for (s, v) in samples.iter().enumerate() {
            for (j, x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(FluxMapError::NotFinite { sample: s, column: COLUMNS[j] });
                }
            }
        }
        let axis = |j: usize, name: &'static str| -> Result<Vec<f64>, FluxMapError> {
            let mut a: Vec<f64> = samples.iter().map(|v| v[j]).collect();
            a.sort_unstable_by(|x, y| x.total_cmp(y));
            a.dedup();
            if a.len() < 3 {
                return Err(FluxMapError::TooFewPoints { axis: name, n: a.len() });
            }
            let span = a[a.len() - 1] - a[0];
            for w in a.windows(2) {
                if w[1] - w[0] <= 1e-9 * span {
                    return Err(FluxMapError::AxisSpacing { axis: name, at_a: w[0] });
                }
            }
            Ok(a)
        };
        let id = axis(0, COLUMNS[0])?;
        let iq = axis(1, COLUMNS[1])?;
        let (nd, nq) = (id.len(), iq.len());
        let mut psi_d = alloc::vec![f64::NAN; nd * nq];
        let mut psi_q = alloc::vec![f64::NAN; nd * nq];
        let mut seen = alloc::vec![false; nd * nq];
        let find = |a: &[f64], x: f64| a.partition_point(|&v| v < x);
        for v in samples {
            let k = find(&iq, v[1]) * nd + find(&id, v[0]);
            if seen[k] {
                return Err(FluxMapError::NotRectangular { i_d_a: v[0], i_q_a: v[1], what: "given twice" });
            }
            seen[k] = true;
            psi_d[k] = v[2];
            psi_q[k] = v[3];
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            return Err(FluxMapError::NotRectangular {
                i_d_a: id[k % nd],
                i_q_a: iq[k / nd],
                what: "missing",
            });
        }
        let map = Grid { id: &id, iq: &iq, psi_d: &psi_d, psi_q: &psi_q };
        map.check_monotone()?;
        let reciprocity = map.check_cells()?;
        let cells = map.hermite_cells();
        let inv_h = |axis: &[f64]| axis.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let (inv_hd, inv_hq) = (inv_h(&id), inv_h(&iq));
        let mut m = Self {
            id,
            iq,
            psi_d,
            psi_q,
            cells,
            inv_hd,
            inv_hq,
            reciprocity,
            i0: Dq::new(0.0, 0.0),
            psi0: Dq::new(0.0, 0.0),
            inv_h0: [0.0; 3],
        };
        // A non-reciprocal map's interpolant bends where no potential fits its samples: report the
        // cause rather than its symptom.
        m.check_interpolant().map_err(|e| {
            if reciprocity.relative > RECIPROCITY_WARN { FluxMapError::NotReciprocal(reciprocity) } else { e }
        })?;
        // Newton start: the linearisation at zero current (clamped into the grid).
        let i0 = Dq::new(0.0f64.clamp(m.id[0], m.id[nd - 1]), 0.0f64.clamp(m.iq[0], m.iq[nq - 1]));
        let e = m.co_energy(i0);
        let det = e.l_dd * e.l_qq - e.l_dq * e.l_dq;
        m.i0 = i0;
        m.psi0 = e.psi;
        m.inv_h0 = [e.l_qq / det, e.l_dd / det, -e.l_dq / det];
        Ok(m)
    }

    /// The i_d axis [A] (ascending).
    pub fn i_d_axis(&self) -> &[f64] {
        &self.id
    }

    /// The i_q axis [A] (ascending).
    pub fn i_q_axis(&self) -> &[f64] {
        &self.iq
    }

    /// The sample at grid node (a along i_d, b along i_q): (ψ_d, ψ_q) [Wb].
    pub fn sample(&self, a: usize, b: usize) -> Dq<f64> {
        let k = b * self.id.len() + a;
        Dq::new(self.psi_d[k], self.psi_q[k])
    }

    /// The reciprocity check's worst cell (module docs); warn above [`RECIPROCITY_WARN`].
    pub fn reciprocity(&self) -> &Reciprocity {
        &self.reciprocity
    }

    /// True if `i` [A] lies inside the grid (the interpolated range).
    pub fn contains(&self, i: Dq<f64>) -> bool {
        let (nd, nq) = (self.id.len(), self.iq.len());
        i.d >= self.id[0] && i.d <= self.id[nd - 1] && i.q >= self.iq[0] && i.q <= self.iq[nq - 1]
    }

    /// The interpolant at the current `i` [A]: W', ψ = ∇W' and the incremental inductances.
    #[inline]
    pub fn co_energy(&self, i: Dq<f64>) -> CoEnergy {
        let (a, t) = locate(&self.id, i.d);
        let (b, u) = locate(&self.iq, i.q);
        let c = &self.cells[b * (self.id.len() - 1) + a];
        let (bx, dbx, ddbx) = hermite(t);
        let (by, dby, ddby) = hermite(u);
        let mut r = [0.0; 4];
        let mut ry = [0.0; 4];
        let mut ryy = [0.0; 4];
        for x in 0..4 {
            let row = &c[4 * x..4 * x + 4];
            r[x] = row[0] * by[0] + row[1] * by[1] + row[2] * by[2] + row[3] * by[3];
            ry[x] = row[0] * dby[0] + row[1] * dby[1] + row[2] * dby[2] + row[3] * dby[3];
            ryy[x] = row[0] * ddby[0] + row[1] * ddby[1] + row[2] * ddby[2] + row[3] * ddby[3];
        }
        let dot = |p: &[f64; 4], q: &[f64; 4]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3];
        let (ihx, ihy) = (self.inv_hd[a], self.inv_hq[b]);
        CoEnergy {
            w: dot(&bx, &r),
            psi: Dq::new(dot(&dbx, &r) * ihx, dot(&bx, &ry) * ihy),
            l_dd: dot(&ddbx, &r) * (ihx * ihx),
            l_qq: dot(&bx, &ryy) * (ihy * ihy),
            l_dq: dot(&dbx, &ry) * (ihx * ihy),
        }
    }

    /// The inverse map i(ψ) [A] for the flux `psi` [Wb]: [`NEWTON_ITERATIONS`] Newton steps from
    /// the zero-current linearisation (module docs).
    #[inline]
    pub fn current(&self, psi: Dq<f64>) -> Dq<f64> {
        let [a, b, c] = self.inv_h0;
        let (ed, eq) = (psi.d - self.psi0.d, psi.q - self.psi0.q);
        let mut i = Dq::new(self.i0.d + (a * ed + c * eq), self.i0.q + (c * ed + b * eq));
        for _ in 0..NEWTON_ITERATIONS {
            let e = self.co_energy(i);
            let (gd, gq) = (e.psi.d - psi.d, e.psi.q - psi.q);
            let det = e.l_dd * e.l_qq - e.l_dq * e.l_dq;
            i = Dq::new(i.d - (e.l_qq * gd - e.l_dq * gq) / det, i.q - (e.l_dd * gq - e.l_dq * gd) / det);
        }
        i
    }

    /// Maximum torque per ampere at the current magnitude `i_s` [A] for `pole_pairs` p, motoring
    /// (i_q ≥ 0): the current angle β ∈ [3π/8, π] maximising T_e(β) = (3/2) p (ψ_d i_q − ψ_q i_d) at
    /// i = i_s (cos β, sin β), by golden-section search with a fixed 80 iterations.
    pub fn mtpa(&self, pole_pairs: f64, i_s: f64) -> MtpaPoint {
        let point = |beta: f64| {
            let (s, c) = Real::sin_cos(beta);
            let i = Dq::new(i_s * c, i_s * s);
            let psi = self.co_energy(i).psi;
            let torque_nm = 1.5 * pole_pairs * (psi.d * i.q - psi.q * i.d);
            MtpaPoint { current_a: i_s, beta_rad: beta, i, torque_nm, flux_wb: psi.d.hypot2(psi.q) }
        };
        if i_s == 0.0 {
            // No current, no torque: the angle is immaterial, report the q axis.
            return point(0.5 * crate::math::PI);
        }
        let g = 0.618_033_988_749_894_8;
        let (mut lo, mut hi) = (0.375 * crate::math::PI, crate::math::PI);
        let mut x1 = hi - g * (hi - lo);
        let mut x2 = lo + g * (hi - lo);
        let (mut f1, mut f2) = (point(x1).torque_nm, point(x2).torque_nm);
        for _ in 0..80 {
            if f1 < f2 {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + g * (hi - lo);
                f2 = point(x2).torque_nm;
            } else {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - g * (hi - lo);
                f1 = point(x1).torque_nm;
            }
        }
        point(0.5 * (lo + hi))
    }

    /// The MTPA curve at `n` ≥ 2 current magnitudes k·i_max/(n − 1), k = 0..n−1 [A]
    /// ([`Self::mtpa`]; at zero current T = 0 and |ψ| = |ψ(0)|).
    pub fn mtpa_curve(&self, pole_pairs: f64, i_max: f64, n: usize) -> Vec<MtpaPoint> {
        (0..n.max(2)).map(|k| self.mtpa(pole_pairs, i_max * k as f64 / (n.max(2) - 1) as f64)).collect()
    }

    /// Checks the interpolant's Hessian is positive definite at every node and cell centre.
    fn check_interpolant(&self) -> Result<(), FluxMapError> {
        let (nd, nq) = (self.id.len(), self.iq.len());
        for b in 0..nq - 1 {
            for a in 0..nd - 1 {
                for (s, t) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                    // Corners evaluated from inside this cell (the Hessian may jump across cells).
                    let s = 1e-9 + s * (1.0 - 2e-9);
                    let t = 1e-9 + t * (1.0 - 2e-9);
                    let i = Dq::new(
                        self.id[a] + s * (self.id[a + 1] - self.id[a]),
                        self.iq[b] + t * (self.iq[b + 1] - self.iq[b]),
                    );
                    let e = self.co_energy(i);
                    if !(e.l_dd > 0.0 && e.l_qq > 0.0 && e.l_dd * e.l_qq - e.l_dq * e.l_dq > 0.0) {
                        return Err(FluxMapError::NotInvertible { i_d_a: i.d, i_q_a: i.q });
                    }
                }
            }
        }
        Ok(())
    }
}

impl Magnetics for FluxMap {
    /// i(ψ) by Newton ([`FluxMap::current`]).
    #[inline]
    fn current(&self, psi: Dq<f64>) -> Dq<f64> {
        FluxMap::current(self, psi)
    }

    /// ψ(i) = ∇W'(i) [Wb].
    #[inline]
    fn flux(&self, i: Dq<f64>) -> Dq<f64> {
        self.co_energy(i).psi
    }

    /// W(ψ) = (3/2)(ψ·i − W'(i)) [J] with i = i(ψ) (up to the constant of W').
    #[inline]
    fn energy_j(&self, psi: Dq<f64>) -> f64 {
        let i = FluxMap::current(self, psi);
        let w = self.co_energy(i).w;
        1.5 * (psi.d * i.d + psi.q * i.q - w)
    }
}

/// The cell of `axis` holding `x` (edge cells continue outside): index and local t ∈ [0, 1] inside.
#[inline(always)]
fn locate(axis: &[f64], x: f64) -> (usize, f64) {
    let n = axis.len();
    let k = axis[1..n - 1].partition_point(|&a| a <= x);
    (k, (x - axis[k]) / (axis[k + 1] - axis[k]))
}

/// Cubic Hermite basis on [0, 1] and its first and second derivatives in t: value at 0, slope at 0,
/// value at 1, slope at 1.
#[inline(always)]
fn hermite(t: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + t, 3.0 * t2 - 2.0 * t3, t3 - t2],
        [6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, 6.0 * t - 6.0 * t2, 3.0 * t2 - 2.0 * t],
        [12.0 * t - 6.0, 6.0 * t - 4.0, 6.0 - 12.0 * t, 6.0 * t - 2.0],
    )
}

/// Derivative of the samples `f` along the axis `x` at node k: the 3-point (non-uniform) formula,
/// central inside and one-sided at the ends (exact for quadratics).
fn node_derivative(x: &[f64], f: &[f64], k: usize) -> f64 {
    let n = x.len();
    let j = k.clamp(1, n - 2);
    let (x0, x1, x2) = (x[j - 1], x[j], x[j + 1]);
    let (f0, f1, f2) = (f[j - 1], f[j], f[j + 1]);
    // Derivative at x[k] of the parabola through the three points (Lagrange form).
    let xk = x[k];
    f0 * ((xk - x1) + (xk - x2)) / ((x0 - x1) * (x0 - x2))
        + f1 * ((xk - x0) + (xk - x2)) / ((x1 - x0) * (x1 - x2))
        + f2 * ((xk - x0) + (xk - x1)) / ((x2 - x0) * (x2 - x1))
}

/// The samples on their axes while a map is being built.
struct Grid<'a> {
    id: &'a [f64],
    iq: &'a [f64],
    psi_d: &'a [f64],
    psi_q: &'a [f64],
}

impl Grid<'_> {
    fn k(&self, a: usize, b: usize) -> usize {
        b * self.id.len() + a
    }

    fn row(&self, f: &[f64], b: usize) -> Vec<f64> {
        (0..self.id.len()).map(|a| f[self.k(a, b)]).collect()
    }

    fn col(&self, f: &[f64], a: usize) -> Vec<f64> {
        (0..self.iq.len()).map(|b| f[self.k(a, b)]).collect()
    }

    /// Samples are finite here, so `<=` is the negation of `>`.
    fn check_monotone(&self) -> Result<(), FluxMapError> {
        let (nd, nq) = (self.id.len(), self.iq.len());
        for b in 0..nq {
            for a in 0..nd - 1 {
                if self.psi_d[self.k(a + 1, b)] <= self.psi_d[self.k(a, b)] {
                    return Err(FluxMapError::NotMonotone {
                        column: "psi_d_wb",
                        i_d_a: self.id[a],
                        i_q_a: self.iq[b],
                    });
                }
            }
        }
        for a in 0..nd {
            for b in 0..nq - 1 {
                if self.psi_q[self.k(a, b + 1)] <= self.psi_q[self.k(a, b)] {
                    return Err(FluxMapError::NotMonotone {
                        column: "psi_q_wb",
                        i_d_a: self.id[a],
                        i_q_a: self.iq[b],
                    });
                }
            }
        }
        Ok(())
    }

    /// Per cell: the discrete incremental inductance matrix's determinant > 0 and the loop
    /// integral ∮ψ·di (trapezoidal edges); returns the worst cell of the reciprocity check.
    fn check_cells(&self) -> Result<Reciprocity, FluxMapError> {
        let (nd, nq) = (self.id.len(), self.iq.len());
        let mut worst = Reciprocity::default();
        let mut worst_rel = -1.0;
        for b in 0..nq - 1 {
            for a in 0..nd - 1 {
                let (hx, hy) = (self.id[a + 1] - self.id[a], self.iq[b + 1] - self.iq[b]);
                let pd = |x: usize, y: usize| self.psi_d[self.k(a + x, b + y)];
                let pq = |x: usize, y: usize| self.psi_q[self.k(a + x, b + y)];
                let l_dd = 0.5 * ((pd(1, 0) - pd(0, 0)) + (pd(1, 1) - pd(0, 1))) / hx;
                let l_qq = 0.5 * ((pq(0, 1) - pq(0, 0)) + (pq(1, 1) - pq(1, 0))) / hy;
                let l_dq = 0.5 * ((pd(0, 1) - pd(0, 0)) + (pd(1, 1) - pd(1, 0))) / hy;
                let l_qd = 0.5 * ((pq(1, 0) - pq(0, 0)) + (pq(1, 1) - pq(0, 1))) / hx;
                if l_dd * l_qq - 0.25 * (l_dq + l_qd) * (l_dq + l_qd) <= 0.0 {
                    return Err(FluxMapError::NotInvertible {
                        i_d_a: 0.5 * (self.id[a] + self.id[a + 1]),
                        i_q_a: 0.5 * (self.iq[b] + self.iq[b + 1]),
                    });
                }
                // ∮ψ·di counter-clockwise: bottom, right, top (reversed), left (reversed).
                let loop_int = 0.5 * hx * (pd(0, 0) + pd(1, 0)) + 0.5 * hy * (pq(1, 0) + pq(1, 1))
                    - 0.5 * hx * (pd(0, 1) + pd(1, 1))
                    - 0.5 * hy * (pq(0, 0) + pq(0, 1));
                let curl = loop_int / (hx * hy);
                let rel = curl.abs() / (0.5 * (l_dd + l_qq));
                if rel > worst_rel {
                    worst_rel = rel;
                    worst = Reciprocity {
                        cell_i_d_a: [self.id[a], self.id[a + 1]],
                        cell_i_q_a: [self.iq[b], self.iq[b + 1]],
                        mismatch_h: curl,
                        relative: rel,
                        loop_energy_j: 1.5 * loop_int,
                    };
                }
            }
        }
        if worst.relative > RECIPROCITY_ERROR {
            return Err(FluxMapError::NotReciprocal(worst));
        }
        Ok(worst)
    }

    /// Spreads a non-reciprocal map's path dependence over the grid: W' ← W' + δ with δ the
    /// least-squares fit of every edge's increment to its Hermite integral g_e (edges weighted by
    /// 1/h_e², so the residuals are slopes [Wb]): the graph Laplacian L δ = Bᵀ r of the path
    /// integral's edge residuals r, by conjugate gradients from δ = 0. For a reciprocal map r is
    /// rounding and δ with it; otherwise the mismatch stays local instead of growing along the
    /// integration path. Load time only (the iteration stops at an exactly zero or 1e-30 relative
    /// residual, plain IEEE arithmetic: the same bits everywhere).
    fn least_squares_correction(&self, w: &mut [f64], l_dd: &[f64], l_qq: &[f64]) {
        let (nd, nq) = (self.id.len(), self.iq.len());
        let n = nd * nq;
        // Edges (i, j, weight, residual): along i_d, then along i_q.
        let mut edges = Vec::with_capacity(2 * n);
        for b in 0..nq {
            for a in 0..nd - 1 {
                let (i, j) = (self.k(a, b), self.k(a + 1, b));
                let h = self.id[a + 1] - self.id[a];
                let g = 0.5 * h * (self.psi_d[i] + self.psi_d[j]) + h * h * (l_dd[i] - l_dd[j]) / 12.0;
                edges.push((i, j, 1.0 / (h * h), g - (w[j] - w[i])));
            }
        }
        for b in 0..nq - 1 {
            for a in 0..nd {
                let (i, j) = (self.k(a, b), self.k(a, b + 1));
                let h = self.iq[b + 1] - self.iq[b];
                let g = 0.5 * h * (self.psi_q[i] + self.psi_q[j]) + h * h * (l_qq[i] - l_qq[j]) / 12.0;
                edges.push((i, j, 1.0 / (h * h), g - (w[j] - w[i])));
            }
        }
        let apply = |x: &[f64], out: &mut [f64]| {
            out.iter_mut().for_each(|o| *o = 0.0);
            for &(i, j, c, _) in &edges {
                let f = c * (x[j] - x[i]);
                out[j] += f;
                out[i] -= f;
            }
        };
        let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).fold(0.0, |s, (a, b)| s + a * b);
        // Normal equations Lδ = Bᵀ r, with (Lδ) = −apply(δ): solve (−apply) δ = rhs.
        let mut rhs = alloc::vec![0.0; n];
        for &(i, j, c, r) in &edges {
            rhs[j] += c * r;
            rhs[i] -= c * r;
        }
        let mut d = alloc::vec![0.0; n];
        let mut r = rhs;
        let mut p = r.clone();
        let mut ap = alloc::vec![0.0; n];
        let mut rr = dot(&r, &r);
        let rr0 = rr;
        for _ in 0..4 * n {
            if rr == 0.0 || rr <= 1e-30 * rr0 {
                break;
            }
            apply(&p, &mut ap);
            ap.iter_mut().for_each(|v| *v = -*v);
            let alpha = rr / dot(&p, &ap);
            for k in 0..n {
                d[k] += alpha * p[k];
                r[k] -= alpha * ap[k];
            }
            let rr1 = dot(&r, &r);
            let beta = rr1 / rr;
            for k in 0..n {
                p[k] = r[k] + beta * p[k];
            }
            rr = rr1;
        }
        for k in 0..n {
            w[k] += d[k];
        }
    }

    /// Node data of the co-energy (module docs) and the per-cell Hermite coefficients.
    fn hermite_cells(&self) -> Vec<[f64; 16]> {
        let (nd, nq) = (self.id.len(), self.iq.len());
        // Self and mutual incremental inductances at the nodes (3-point differences).
        let mut l_dd = alloc::vec![0.0; nd * nq];
        let mut l_qq = alloc::vec![0.0; nd * nq];
        let mut l_dq = alloc::vec![0.0; nd * nq];
        for b in 0..nq {
            let rd = self.row(self.psi_d, b);
            let rq = self.row(self.psi_q, b);
            for a in 0..nd {
                let k = self.k(a, b);
                l_dd[k] = node_derivative(self.id, &rd, a);
                l_dq[k] = 0.5 * node_derivative(self.id, &rq, a);
            }
        }
        for a in 0..nd {
            let cd = self.col(self.psi_d, a);
            let cq = self.col(self.psi_q, a);
            for b in 0..nq {
                let k = self.k(a, b);
                l_qq[k] = node_derivative(self.iq, &cq, b);
                l_dq[k] += 0.5 * node_derivative(self.iq, &cd, b);
            }
        }
        // W' at the nodes: along the first row with ψ_d, then up every column with ψ_q, each step
        // the Hermite (corrected trapezoidal) rule ∫f = h(f₀ + f₁)/2 + h²(f₀' − f₁')/12.
        let mut w = alloc::vec![0.0; nd * nq];
        for a in 1..nd {
            let (k0, k1) = (self.k(a - 1, 0), self.k(a, 0));
            let h = self.id[a] - self.id[a - 1];
            w[k1] =
                w[k0] + 0.5 * h * (self.psi_d[k0] + self.psi_d[k1]) + h * h * (l_dd[k0] - l_dd[k1]) / 12.0;
        }
        for a in 0..nd {
            for b in 1..nq {
                let (k0, k1) = (self.k(a, b - 1), self.k(a, b));
                let h = self.iq[b] - self.iq[b - 1];
                w[k1] = w[k0]
                    + 0.5 * h * (self.psi_q[k0] + self.psi_q[k1])
                    + h * h * (l_qq[k0] - l_qq[k1]) / 12.0;
            }
        }
        self.least_squares_correction(&mut w, &l_dd, &l_qq);
        let mut cells = Vec::with_capacity((nd - 1) * (nq - 1));
        for b in 0..nq - 1 {
            for a in 0..nd - 1 {
                let (hx, hy) = (self.id[a + 1] - self.id[a], self.iq[b + 1] - self.iq[b]);
                let mut c = [0.0; 16];
                for x in 0..4 {
                    for y in 0..4 {
                        let k = self.k(a + x / 2, b + y / 2);
                        c[4 * x + y] = match (x % 2, y % 2) {
                            (0, 0) => w[k],
                            (1, 0) => self.psi_d[k] * hx,
                            (0, 1) => self.psi_q[k] * hy,
                            _ => l_dq[k] * (hx * hy),
                        };
                    }
                }
                cells.push(c);
            }
        }
        cells
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MotorParams;
    use crate::plant::LinearMagnetics;
    use alloc::string::ToString;

    /// Samples of the Table 1 constant-inductance machine on a non-uniform grid.
    fn linear_samples() -> Vec<[f64; 4]> {
        let m = MotorParams::table1_reproduce();
        let ids = [-300.0, -240.0, -200.0, -150.0, -100.0, -60.0, -20.0, 0.0, 30.0, 80.0, 150.0];
        let iqs = [-300.0, -200.0, -130.0, -50.0, 0.0, 40.0, 100.0, 170.0, 240.0, 300.0];
        let mut s = Vec::new();
        for &q in &iqs {
            for &d in &ids {
                s.push([d, q, m.ld_h * d + m.flux_pm_wb, m.lq_h * q]);
            }
        }
        s
    }

    /// A reciprocal saturated map from an analytic co-energy with cross-saturation:
    /// W' = Φ i_d + ½L_d i_d² + L_σ i_q²/2 + (L_q − L_σ) A(i_q) − κ i_d i_q²/(1 + i_q²/I_x²).
    fn saturated_samples(kappa_scale: f64, skew: f64) -> Vec<[f64; 4]> {
        let (phi, ld, lq, ls, a, kap, ix) = (0.148, 0.54e-3, 1.05e-3, 0.35e-3, 60.0, 1.0e-6, 150.0);
        let mut s = Vec::new();
        for jb in 0..=30 {
            let q = -300.0 + 20.0 * jb as f64;
            for ja in 0..=25 {
                let d = -300.0 + 20.0 * ja as f64;
                let den = 1.0 + q * q / (ix * ix);
                let h = q * q / den;
                let dh = 2.0 * q / (den * den);
                let psi_d = phi + ld * d - kappa_scale * kap * h + skew * q;
                let psi_q = ls * q + (lq - ls) * a * Real::atan2(q, a) - kappa_scale * kap * d * dh;
                s.push([d, q, psi_d, psi_q]);
            }
        }
        s
    }

    #[test]
    fn a_linear_map_is_reproduced_exactly_and_inverts_to_the_linear_plant() {
        let map = FluxMap::from_samples(&linear_samples()).unwrap();
        let lin = LinearMagnetics::new(&MotorParams::table1_reproduce());
        assert!(map.reciprocity().relative < 1e-12, "{:?}", map.reciprocity());
        let mut worst: f64 = 0.0;
        for k in 0..400 {
            let i = Dq::new(-290.0 + 1.1 * k as f64, -280.0 + 1.37 * k as f64);
            let e = map.co_energy(i);
            let psi = lin.flux(i);
            assert!((e.psi.d - psi.d).abs() < 1e-14 && (e.psi.q - psi.q).abs() < 1e-14, "{i:?}");
            assert!(
                (e.l_dd - 0.54e-3).abs() < 1e-15 && (e.l_qq - 1.05e-3).abs() < 1e-15 && e.l_dq.abs() < 1e-15
            );
            let a = map.current(psi);
            let b = lin.current(psi);
            worst = worst.max((a.d - b.d).abs()).max((a.q - b.q).abs());
            // Energy up to W'(first corner): differences agree with the linear W.
            let de = map.energy_j(psi) - map.energy_j(lin.flux(Dq::new(0.0, 0.0)));
            assert!((de - lin.energy_j(psi)).abs() < 1e-9 * (1.0 + lin.energy_j(psi)), "{i:?}");
        }
        assert!(worst < 1e-9, "{worst} A");
    }

    #[test]
    fn inverting_and_reapplying_the_saturated_map_is_the_identity() {
        let map = FluxMap::from_samples(&saturated_samples(1.0, 0.0)).unwrap();
        let mut worst: f64 = 0.0;
        for jq in 0..=60 {
            for jd in 0..=50 {
                let i = Dq::new(-299.0 + 9.95 * jd as f64, -299.0 + 9.97 * jq as f64);
                let back = map.current(map.flux(i));
                worst = worst.max((back.d - i.d).abs()).max((back.q - i.q).abs());
            }
        }
        assert!(worst < 1e-9, "{worst} A");
        // The samples are matched at the nodes.
        let e = map.co_energy(Dq::new(-100.0, 60.0));
        let s = map.sample(10, 18);
        assert!((e.psi.d - s.d).abs() < 1e-15 && (e.psi.q - s.q).abs() < 1e-15);
    }

    #[test]
    fn grid_checks_name_the_problem() {
        let mut s = linear_samples();
        s.pop();
        assert!(matches!(
            FluxMap::from_samples(&s),
            Err(FluxMapError::NotRectangular { what: "missing", .. })
        ));
        let mut s = linear_samples();
        let d = s[3];
        s[4] = d;
        assert!(matches!(FluxMap::from_samples(&s), Err(FluxMapError::NotRectangular { .. })));
        let mut s = linear_samples();
        s[5][2] = f64::NAN;
        assert_eq!(
            FluxMap::from_samples(&s).unwrap_err(),
            FluxMapError::NotFinite { sample: 5, column: "psi_d_wb" }
        );
        let mut s = linear_samples();
        s[5][2] = s[4][2] - 1e-3; // ψ_d falls between i_d = −100 and −60 A.
        let e = FluxMap::from_samples(&s).unwrap_err();
        assert!(matches!(e, FluxMapError::NotMonotone { column: "psi_d_wb", .. }), "{e}");
        assert!(e.to_string().contains("(-100, -300)"), "{e}");
    }

    #[test]
    fn a_non_reciprocal_map_is_refused_naming_its_worst_cell() {
        // ψ_d gains 0.2 mH·i_q without the matching ψ_q term: curl −0.2 mH everywhere.
        let e = FluxMap::from_samples(&saturated_samples(1.0, 0.2e-3)).unwrap_err();
        let FluxMapError::NotReciprocal(r) = e.clone() else { panic!("{e}") };
        assert!((r.mismatch_h + 0.2e-3).abs() < 0.02e-3, "{r:?}");
        assert!(r.relative > RECIPROCITY_ERROR && r.loop_energy_j < 0.0);
        assert!(e.to_string().contains("worst cell"), "{e}");
        // A smaller global skew (0.7 %) bends the interpolant out of positive definiteness far
        // from the origin: refused, naming the cause.
        let e = FluxMap::from_samples(&saturated_samples(1.0, 3e-6)).unwrap_err();
        assert!(matches!(e, FluxMapError::NotReciprocal(r) if r.relative < RECIPROCITY_ERROR), "{e}");
        // Local noise of the same size (one sample of ψ_d off by 0.2 mWb) passes, its mismatch
        // reported above the warning level and kept local by the least-squares co-energy.
        let mut s = saturated_samples(1.0, 0.0);
        s[15 * 26 + 10][2] += 2e-4;
        let m = FluxMap::from_samples(&s).unwrap();
        let r = *m.reciprocity();
        assert!(r.relative > RECIPROCITY_WARN && r.relative < RECIPROCITY_ERROR, "{r:?}");
        assert!(r.cell_i_d_a[0] <= -100.0 && r.cell_i_d_a[1] >= -100.0 && r.cell_i_q_a[1] >= 0.0, "{r:?}");
        let back = m.current(m.flux(Dq::new(-150.0, 120.0)));
        assert!((back.d + 150.0).abs() < 1e-9 && (back.q - 120.0).abs() < 1e-9);
        // The analytic co-energy map is reciprocal to its discretisation error.
        let m = FluxMap::from_samples(&saturated_samples(1.0, 0.0)).unwrap();
        assert!(m.reciprocity().relative < RECIPROCITY_WARN, "{:?}", m.reciprocity());
    }

    #[test]
    fn csv_reading() {
        let text = "# comment\ni_q_a, i_d_a ,psi_d_wb,psi_q_wb,torque_nm\n\
                    0,0,0.1,0,1\n0,1,0.2,0,1\n0,2,0.3,0,1\n1,0,0.1,1,1\n1,1,0.2,1,1\n1,2,0.3,1,1\n\
                    2,0,0.1,2,1\n2,1,0.2,2,1\n2,2,0.3,2,1\n";
        let m = FluxMap::from_csv_str(text).unwrap();
        assert_eq!(m.i_d_axis(), &[0.0, 1.0, 2.0]);
        assert_eq!(m.sample(2, 1), Dq::new(0.3, 1.0));
        assert_eq!(
            FluxMap::from_csv_str("i_d_a,i_q_a,psi_d_wb\n").unwrap_err(),
            FluxMapError::MissingColumn("psi_q_wb")
        );
        let e = FluxMap::from_csv_str("i_d_a,i_q_a,psi_d_wb,psi_q_wb\n1,2,x,4\n").unwrap_err();
        assert_eq!(e, FluxMapError::Csv { line: 2, detail: "a field is not a number" });
    }

    #[test]
    fn linear_mtpa_matches_the_closed_form() {
        // Spec §4.5: |I_s| = 58.9027 A gives i_d = −11.1058 A, T = 40 N·m.
        let map = FluxMap::from_samples(&linear_samples()).unwrap();
        let p = map.mtpa(3.0, 58.9027);
        assert!((p.i.d + 11.1058).abs() < 1e-3 && (p.torque_nm - 40.0).abs() < 1e-3, "{p:?}");
        assert!((p.flux_wb - 0.154447).abs() < 1e-5, "{p:?}");
    }
}
