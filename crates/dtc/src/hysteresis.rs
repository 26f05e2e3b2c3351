//! Hysteresis comparators (spec motor-control §3.3, normative definitions).

use pmsm::math::Real;

/// Two-level flux comparator with half-band h_ψ [Wb]. Output c_ψ ∈ {0 (decrease), 1 (increase)}.
#[derive(Clone, Copy, Debug)]
pub struct FluxComparator<T> {
    half_band: T,
    state: u8,
}

impl<T: Real> FluxComparator<T> {
    /// New comparator, initial state 1.
    pub fn new(half_band: T) -> Self {
        Self { half_band, state: 1 }
    }
    /// Updates with e_ψ = ψ* − |ψ̂_s|: > +h → 1, < −h → 0, else unchanged.
    #[inline]
    pub fn update(&mut self, e_psi: T) -> u8 {
        if e_psi > self.half_band {
            self.state = 1;
        } else if e_psi < -self.half_band {
            self.state = 0;
        }
        self.state
    }
    /// Current output.
    pub fn state(&self) -> u8 {
        self.state
    }
}

/// Three-level torque comparator with half-band h_T [N·m] and inner thresholds at 0.
/// Output c_T ∈ {−1, 0, +1}.
#[derive(Clone, Copy, Debug)]
pub struct TorqueComparator<T> {
    half_band: T,
    state: i8,
}

impl<T: Real> TorqueComparator<T> {
    /// New comparator, initial state 0.
    pub fn new(half_band: T) -> Self {
        Self { half_band, state: 0 }
    }
    /// Updates with e_T = T* − T̂_e (spec §3.3).
    #[inline]
    pub fn update(&mut self, e_t: T) -> i8 {
        if e_t >= self.half_band {
            self.state = 1;
        } else if e_t <= -self.half_band {
            self.state = -1;
        } else if (self.state == 1 && e_t <= T::ZERO) || (self.state == -1 && e_t >= T::ZERO) {
            self.state = 0;
        }
        self.state
    }
    /// Current output.
    pub fn state(&self) -> i8 {
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flux_band() {
        let mut c = FluxComparator::new(0.002);
        assert_eq!(c.update(0.0), 1);
        assert_eq!(c.update(-0.0021), 0);
        assert_eq!(c.update(0.0019), 0);
        assert_eq!(c.update(0.0021), 1);
        assert_eq!(c.update(-0.002), 1); // boundary is not beyond the band
    }

    #[test]
    fn torque_three_level() {
        let mut c = TorqueComparator::new(0.5);
        assert_eq!(c.update(0.3), 0);
        assert_eq!(c.update(0.5), 1);
        assert_eq!(c.update(0.1), 1);
        assert_eq!(c.update(0.0), 0);
        assert_eq!(c.update(-0.3), 0);
        assert_eq!(c.update(-0.5), -1);
        assert_eq!(c.update(-0.1), -1);
        assert_eq!(c.update(0.0), 0);
    }
}
