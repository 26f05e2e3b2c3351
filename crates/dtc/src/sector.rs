//! Sector detection (spec motor-control §3.4).

use pmsm::math::Real;

/// Sector k ∈ 1..=6 centred on V_k: k = ⌊((θ_s + π/6) mod 2π)/(π/3)⌋ + 1, clamped to 1..=6.
/// Sector 1 is [−30°, 30°); a boundary belongs to the sector that starts there.
#[inline]
pub fn sector<T: Real>(theta_s: T) -> u8 {
    let sixth = T::PI / T::from_f64(6.0);
    let x = pmsm::math::wrap_2pi(theta_s + sixth);
    // Compare in T (no f64 on an f32 target): k = number of whole sixths below x, clamped to 0..=5.
    let q = (x / (T::PI / T::from_f64(3.0))).floor();
    let mut k = 0u8;
    let mut edge = T::ONE;
    while k < 5 && q >= edge {
        k += 1;
        edge += T::ONE;
    }
    k + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sector_boundaries() {
        let d = |deg: f64| deg * core::f64::consts::PI / 180.0;
        assert_eq!(sector(d(0.0)), 1);
        assert_eq!(sector(d(-29.9)), 1);
        assert_eq!(sector(d(29.9)), 1);
        assert_eq!(sector(d(30.0001)), 2);
        assert_eq!(sector(d(89.9)), 2);
        assert_eq!(sector(d(180.0)), 4);
        assert_eq!(sector(d(-180.0)), 4);
        assert_eq!(sector(d(-100.0)), 5);
        assert_eq!(sector(d(-90.0)), 6);
        assert_eq!(sector(d(-30.0001)), 6);
        assert_eq!(sector(d(330.0) - 1e-9), 6);
        assert_eq!(sector(0.0f32), 1);
    }
}
