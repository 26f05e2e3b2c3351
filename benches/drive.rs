//! Benchmarks: one DTC control step, one plant period, whole Test 1.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use dtc::{
    ControllerModel, DriveController, DriveInputs, DriveSettings, FluxEstimatorKind, HysteresisTable,
    SmcParams, ZeroVectorMode,
};
use pmsm::{AlphaBeta, Machine, MechParams, MotorParams, SwitchState, rk4_step};
use std::hint::black_box;
use std::time::Duration;

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

fn dtc_step(c: &mut Criterion) {
    let m = MotorParams::default();
    let settings = DriveSettings {
        model: ControllerModel::<f64>::from_motor(&m),
        i_max: m.i_max_a,
        ts: 20e-6,
        speed_divider: 5, // as in Test 1: the speed loop and MTPA run every 5th step
        flux_estimator: FluxEstimatorKind::Pure,
        smc: SmcParams::default(),
        flux_cap_v_dc: None,
        theta_elec0: 0.0,
    };
    let mut ctrl =
        DriveController::new(&settings, HysteresisTable::new(0.002, 0.5, ZeroVectorMode::MinSwitching));
    let mut k = 0u32;
    c.bench_function("dtc_control_step_f64 (estimator+SMC+MTPA+table)", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let th = (k % 1000) as f64 * 6.283e-3;
            let inp = DriveInputs {
                i_ab: AlphaBeta::new(20.0 * pmsm::Real::cos(th), 20.0 * pmsm::Real::sin(th)),
                v_prev: SwitchState::ACTIVE[(k % 6) as usize].voltage(400.0),
                theta_elec: th,
                speed_mech: 399.0,
                speed_ref: 400.0,
                accel_ref: 0.0,
                speed_elec: 1197.0,
            };
            black_box(ctrl.update(black_box(&inp)))
        })
    });
}

fn plant_period(c: &mut Criterion) {
    let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
    let mut x = m.initial_state(400.0, 0.0);
    let v = SwitchState::V2.voltage(400.0);
    c.bench_function("plant_period (4 RK4 sub-steps)", |b| {
        b.iter(|| {
            for j in 0..4 {
                x = rk4_step(&x, j as f64 * 5e-6, 5e-6, |_, s| m.derivative(s, v, 15.0));
            }
            if !x.psi.d.is_finite() || x.psi.norm() > 1.0 {
                x = m.initial_state(400.0, 0.0);
            }
            black_box(x)
        })
    });
}

fn whole_test1(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.bench_function("test1_1s_dtc_encoder", |b| {
        b.iter(|| black_box(evtraction::test1::run(evtraction::config::Test1Config::default()).unwrap().0))
    });
    g.finish();
}

criterion_group! { name = benches; config = config(); targets = dtc_step, plant_period, whole_test1 }
criterion_main!(benches);
