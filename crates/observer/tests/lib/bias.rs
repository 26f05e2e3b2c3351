//! Steady-state angle bias with exact parameters, and the mid-interval voltage rotation that
//! removes the ω_e T_s/2 bias (spec §5.3, "timing detail").

use crate::harness::{TS, Trace, run_f64};
use observer::{Discretisation, Mras, MrasParams, VoltageTiming};
use pmsm::Dq;

const SPEED: f64 = 400.0;
const STEPS: usize = 5000; // 100 ms; the mean is taken over the last 40 ms

fn bias(timing: VoltageTiming, disc: Discretisation) -> (f64, f64) {
    let p = MrasParams::<f64> {
        voltage_timing: timing,
        discretisation: disc,
        speed_elec0: 3.0 * SPEED,
        ..Default::default()
    };
    let mut m = Mras::new(p).unwrap();
    let (tr, _) = run_f64(&mut m, SPEED, Dq::new(-20.0, 40.0), false, STEPS);
    let (mean_t, max_t) = Trace::stats(&tr.angle_err, STEPS - 2000);
    let (mean_w, _) = Trace::stats(&tr.speed_err, STEPS - 2000);
    println!(
        "{timing:?}/{disc:?}: angle bias {mean_t:.3e} rad (max {max_t:.3e}), speed bias {mean_w:.2e} rad/s"
    );
    (mean_t, mean_w)
}

#[test]
fn mid_interval_rotation_keeps_the_angle_bias_below_4e_4_rad() {
    for disc in [Discretisation::ForwardEuler, Discretisation::ExactZoh] {
        let (b, w) = bias(VoltageTiming::MidInterval, disc);
        assert!(b.abs() < 4e-4, "{disc:?}: bias {b}");
        assert!(w.abs() < 1e-3, "{disc:?}: speed bias {w}");
    }
}

#[test]
fn sample_instant_rotation_biases_the_angle_by_about_half_a_period() {
    let expected = 3.0 * SPEED * TS / 2.0; // 0.012 rad
    let (b, _) = bias(VoltageTiming::SampleInstant, Discretisation::ForwardEuler);
    // θ̂ lags by ≈ ω_e T_s/2; not exactly, since the magnet offset Φ_f/L_d of the primed currents
    // does not rotate with the frame error (measured 0.0107 rad = 0.89 ω_e T_s/2 at this point).
    assert!(b < 0.0 && (0.7..1.1).contains(&(b.abs() / expected)), "bias {b}, expected ≈ −{expected}");
}
