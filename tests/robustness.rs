//! Pins which robustness cases hold, so a regression or an improvement is seen (spec §3.1, §5.5).

use evtraction::config::{SpeedSource, Test1Config};
use evtraction::robustness;

/// Measured: the pure integrator loses synchronism with any R_s error (the spec predicts R_s +10 %),
/// sensored `Hybrid` tolerates ±30 %, sensorless `Hybrid` does not survive an R_s error at start-up.
const LOST: [(&str, &str, &str); 9] = [
    ("encoder", "pure", "rs x0.7"),
    ("encoder", "pure", "rs x1.1"),
    ("encoder", "pure", "rs x1.3"),
    ("mras", "pure", "rs x0.7"),
    ("mras", "pure", "rs x1.1"),
    ("mras", "pure", "rs x1.3"),
    ("mras", "hybrid", "rs x0.7"),
    ("mras", "hybrid", "rs x1.1"),
    ("mras", "hybrid", "rs x1.3"),
];

#[test]
fn robustness_outcomes_are_pinned() {
    let mut base = Test1Config::default();
    base.control.controller = evtraction::config::ControllerKind::Dtc;
    let results = robustness::run(&base, |_, _, _| {}).unwrap();
    assert_eq!(results.len(), 52);
    let mut lost: Vec<(&str, &str, &str)> = results
        .iter()
        .filter(|r| !r.held)
        .map(|r| {
            let s = match r.speed_source {
                SpeedSource::Encoder => "encoder",
                SpeedSource::Mras => "mras",
            };
            (s, r.flux_estimator, r.perturbation.label)
        })
        .collect();
    lost.sort();
    let mut want = LOST.to_vec();
    want.sort();
    assert_eq!(lost, want);
    // Every held case is within the Test-1 band and reports finite observer errors.
    for r in results.iter().filter(|r| r.held) {
        let m = r.metrics.as_ref().unwrap();
        assert!(m.observer.pre.speed_error_rms_rad_s.is_finite());
    }
    let md = robustness::markdown(&results);
    assert_eq!(md.lines().count(), 54);
}
