//! Known weaknesses (spec §5.5) as tests: with a wrong model the observer still tracks the speed on
//! average (else the angle would drift without bound), with a bounded angle bias.

use crate::harness::{Trace, run_f64};
use observer::{Mras, MrasLaw, MrasParams};
use pmsm::{Dq, MotorModel, MotorParams};

#[test]
fn parameter_mismatch_gives_a_bounded_angle_bias_and_no_mean_speed_error() {
    let base = MotorParams::default();
    let cases = [
        ("Rs +30%", base.scaled(1.3, 1.0, 1.0, 1.0)),
        ("Rs -30%", base.scaled(0.7, 1.0, 1.0, 1.0)),
        ("Phi_f +10%", base.scaled(1.0, 1.0, 1.0, 1.1)),
        ("Phi_f -10%", base.scaled(1.0, 1.0, 1.0, 0.9)),
        ("Lq +20%", base.scaled(1.0, 1.0, 1.2, 1.0)),
        ("Lq -20%", base.scaled(1.0, 1.0, 0.8, 1.0)),
    ];
    let steps = 5000;
    for law in [MrasLaw::Weighted, MrasLaw::Paper28, MrasLaw::Identity] {
        for (name, model) in cases {
            let p = MrasParams::<f64> {
                model: MotorModel::from_motor(&model),
                law,
                speed_elec0: 3.0 * 380.0,
                ..Default::default()
            };
            let mut m = Mras::new(p).unwrap();
            let (tr, _) = run_f64(&mut m, 400.0, Dq::new(-20.0, 40.0), false, steps);
            let (bias, max_t) = Trace::stats(&tr.angle_err, steps - 2000);
            let (mean_w, max_w) = Trace::stats(&tr.speed_err, steps - 2000);
            println!(
                "{law:?} {name}: angle bias {bias:.4} rad (max {max_t:.4}), speed mean {mean_w:.2e} max \
                 {max_w:.2e} rad/s"
            );
            assert!(bias.abs() < 0.3, "{law:?} {name}: angle bias {bias}");
            assert!(mean_w.abs() < 0.05, "{law:?} {name}: mean speed error {mean_w}");
        }
    }
}
