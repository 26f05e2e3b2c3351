//! Front-wheel steering geometry (spec vehicle §5.1).
//!
//! The driver input δ is the bicycle-equivalent road-wheel angle [rad], δ > 0 steering left (ISO
//! 8855, §0.1). Only the front wheels (code 0 = front right, 2 = front left) steer.

use crate::params::Params;
use numerics::gateway as math;
use serde::{Deserialize, Serialize};

/// Front steering geometry (spec vehicle §5.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SteeringGeometry {
    /// Instantaneous centre on the rear-axle line at R = L/tan δ. Default.
    #[default]
    Ackermann,
    /// δ_1 = δ_3 = δ (the paper's literal single δ).
    Parallel,
}

/// Per-wheel road-wheel angles [δ_1, δ_2, δ_3, δ_4] in code order [rad] for the bicycle angle
/// `delta` [rad] (spec vehicle §5.1): Ackermann
/// δ_3 = atan(L tan δ/(L − d tan δ)) (front left), δ_1 = atan(L tan δ/(L + d tan δ)) (front right);
/// parallel δ_1 = δ_3 = δ; rear wheels 0.
pub fn wheel_angles(geometry: SteeringGeometry, wheelbase_m: f64, half_track_m: f64, delta: f64) -> [f64; 4] {
    match geometry {
        SteeringGeometry::Parallel => [delta, 0.0, delta, 0.0],
        SteeringGeometry::Ackermann => {
            if delta == 0.0 {
                return [0.0; 4];
            }
            let l = wheelbase_m;
            let t = math::tan(delta);
            let right = math::atan(l * t / (l + half_track_m * t));
            let left = math::atan(l * t / (l - half_track_m * t));
            [right, 0.0, left, 0.0]
        }
    }
}

/// [`wheel_angles`] with the geometry, wheelbase and half track of `p` (spec vehicle §5.1).
#[inline]
pub fn wheel_angles_for(p: &Params, delta: f64) -> [f64; 4] {
    wheel_angles(p.steering, p.wheelbase_m(), p.half_track_m(), delta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ackermann_values_of_spec() {
        let a = wheel_angles(SteeringGeometry::Ackermann, 2.525, 0.75, 0.1);
        assert!((a[0] - 0.09712).abs() < 5e-6, "{}", a[0]);
        assert!((a[2] - 0.10305).abs() < 5e-6, "{}", a[2]);
        assert_eq!(a[1], 0.0);
        assert_eq!(a[3], 0.0);
        // Mirror: a right turn swaps the wheels and the signs, bit for bit.
        let b = wheel_angles(SteeringGeometry::Ackermann, 2.525, 0.75, -0.1);
        assert_eq!(b[0], -a[2]);
        assert_eq!(b[2], -a[0]);
        // Both wheels point at one centre on the rear-axle line: tan δ_i = L/(R ± d).
        let r = 2.525 / math::tan(0.1);
        assert!((math::tan(a[2]) - 2.525 / (r - 0.75)).abs() < 1e-12);
        assert!((math::tan(a[0]) - 2.525 / (r + 0.75)).abs() < 1e-12);
    }
}
