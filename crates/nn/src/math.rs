//! The transcendental functions this crate needs beyond [`pmsm::math::Real`], through `libm`
//! (spec motor-control "Decisions": bit-exact everywhere). Only the weight initialisation uses them.

/// xʸ in f64 (libm `pow`, the same bits on every machine).
#[inline]
pub(crate) fn pow_f64(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}
