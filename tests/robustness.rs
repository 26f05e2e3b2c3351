//! Pins which robustness cases hold, so a regression or an improvement is seen (spec §3.1, §5.5).

use evtraction::config::{SpeedSource, Test1Config};
use evtraction::robustness;

/// Measured: the pure integrator loses synchronism with any R_s error (the spec predicts R_s +10 %),
/// sensored `Hybrid` tolerates ±30 %, sensorless `Hybrid` does not survive an R_s error at start-up.
/// Uncompensated dead time with the device drops: t_d = 0.5 µs holds everywhere; from 1 µs the pure
/// integrator (either speed source) and the sensorless `Hybrid` lose hold during the start-up, where
/// the dead-time error is large next to the back-EMF; the sensored `Hybrid` holds up to 2 µs.
/// With the controller's dead-time compensation every mode holds t_d = 2 µs.
const LOST: [(&str, &str, &str); 15] = [
    ("encoder", "pure", "rs x0.7"),
    ("encoder", "pure", "rs x1.1"),
    ("encoder", "pure", "rs x1.3"),
    ("mras", "pure", "rs x0.7"),
    ("mras", "pure", "rs x1.1"),
    ("mras", "pure", "rs x1.3"),
    ("mras", "hybrid", "rs x0.7"),
    ("mras", "hybrid", "rs x1.1"),
    ("mras", "hybrid", "rs x1.3"),
    ("encoder", "pure", "td 1 us + drops"),
    ("encoder", "pure", "td 2 us + drops"),
    ("mras", "pure", "td 1 us + drops"),
    ("mras", "pure", "td 2 us + drops"),
    ("mras", "hybrid", "td 1 us + drops"),
    ("mras", "hybrid", "td 2 us + drops"),
];

#[test]
fn robustness_outcomes_are_pinned() {
    let mut base = Test1Config::default();
    base.control.controller = evtraction::config::ControllerKind::Dtc;
    let map =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/flux-maps/table1-saturated.csv");
    let results = robustness::run_with_map(&base, &map.to_string_lossy(), |_, _, _| {}).unwrap();
    assert_eq!(results.len(), 72);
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
    assert_eq!(md.lines().count(), 74);
}
