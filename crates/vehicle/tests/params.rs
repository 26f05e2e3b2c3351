//! Parameter validation and config round trips (spec vehicle §0.3, CONVENTIONS 6-7).

use vehicle::{Params, Scenario};

#[test]
fn bad_params_are_rejected_naming_field_and_unit() {
    let base = Params::paper();
    let cases: [(Params, &str, &str); 7] = [
        (Params { mass_kg: 0.0, ..base }, "vehicle.mass_kg", "kg"),
        (Params { wheel_radius_m: f64::NAN, ..base }, "vehicle.wheel_radius_m", "m"),
        (Params { gear_ratio: -2.0, ..base }, "vehicle.gear_ratio", "-"),
        (Params { motor_inertia_kgm2: -0.1, ..base }, "vehicle.motor_inertia_kgm2", "kg m^2"),
        (Params { load_transfer_lag_s: 0.0, ..base }, "vehicle.load_transfer_lag_s", "s"),
        (
            Params { cornering_stiffness_rear_npr: -1.0, ..base },
            "vehicle.cornering_stiffness_rear_npr",
            "N/rad",
        ),
        (Params { slip_speed_floor_mps: 0.0, ..base }, "vehicle.slip_speed_floor_mps", "m/s"),
    ];
    for (p, field, unit) in cases {
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.unit), (field, unit));
        let msg = e.to_string();
        assert!(msg.contains(field) && msg.contains(unit), "{msg}");
    }
}

#[test]
fn serde_defaults_and_unknown_fields() {
    let p: Params = serde_json::from_str(r#"{"mass_kg": 1600.0, "steering": "parallel"}"#).unwrap();
    assert_eq!(p.mass_kg, 1600.0);
    assert_eq!(p.steering, vehicle::SteeringGeometry::Parallel);
    assert_eq!(p.gear_ratio, 1.0);
    assert_eq!(p.motor_inertia_kgm2, 0.02);
    assert!(serde_json::from_str::<Params>(r#"{"mass": 1600.0}"#).is_err());
    let back: Params = serde_json::from_str(&serde_json::to_string(&Params::paper()).unwrap()).unwrap();
    assert_eq!(back, Params::paper());
    let sc: Scenario = serde_json::from_str(r#"{"ed_mode": "steady_state_yaw"}"#).unwrap();
    assert_eq!(sc.ed_mode, vehicle::EdMode::SteadyStateYaw);
    assert_eq!(sc.peak_steer_rad, 0.05);
}
