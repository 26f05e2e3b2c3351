//! Benchmarks: one DTC control step, one plant period, whole Test 1.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use dtc::{
    DriveController, DriveInputs, DriveSettings, FluxEstimatorKind, HysteresisTable, SmcParams,
    ZeroVectorMode,
};
use evtraction::Stepper;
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
    // Speed loop and MTPA every 5th step, as in Test 1.
    let settings =
        DriveSettings::<f64>::from_motor(&m, 20e-6, 5, FluxEstimatorKind::Pure, SmcParams::default());
    let mut ctrl =
        DriveController::new(&settings, HysteresisTable::new(0.002, 0.5, ZeroVectorMode::MinSwitching));
    // Inputs precomputed (a rotating current, cycling voltages) so the loop times the controller only.
    let inputs: Vec<DriveInputs<f64>> = (0..1000)
        .map(|k| {
            let th = k as f64 * 6.283e-3;
            DriveInputs {
                i_ab: AlphaBeta::new(20.0 * pmsm::Real::cos(th), 20.0 * pmsm::Real::sin(th)),
                v_prev: SwitchState::ACTIVE[k % 6].voltage(400.0),
                theta_elec: th,
                speed_mech: 399.0,
                speed_ref: 400.0,
                accel_ref: 0.0,
                speed_elec: 1197.0,
            }
        })
        .collect();
    let mut k = 0usize;
    c.bench_function("dtc_control_step_f64 (estimator+SMC+MTPA+table)", |b| {
        b.iter(|| {
            k = (k + 1) % inputs.len();
            black_box(ctrl.update(black_box(&inputs[k])))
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

/// The `fast` scheme's plant period: one sin/cos, 4 sub-steps rotated by angle addition.
fn plant_period_angle_addition(c: &mut Criterion) {
    let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
    let mut x = m.initial_state(400.0, 0.0);
    let v = SwitchState::V2.voltage(400.0);
    c.bench_function("plant_period_angle_addition (4 RK4 sub-steps, one sin/cos)", |b| {
        b.iter(|| {
            let (_, sc) = m.outputs_and_angle(&x);
            let v0 = m.period_voltage(v, sc);
            let mut l = pmsm::MachineState { theta_mech: 0.0, ..x };
            for _ in 0..4 {
                l = m.substep_rotating(&l, v0, 15.0, 5e-6);
            }
            x = pmsm::MachineState { theta_mech: x.theta_mech + l.theta_mech, ..l };
            if !x.psi.d.is_finite() || x.psi.norm() > 1.0 {
                x = m.initial_state(400.0, 0.0);
            }
            black_box(x)
        })
    });
}

/// Times one DTNC decision of `sel` at the fixed errors `(e_T, e_ψ)` = `e`, the angle `theta(k)`
/// [rad] of the step counter `k` (shared by the decision benchmarks, so each goes on where the
/// previous stopped).
fn dtnc_decision<T: pmsm::Real>(
    c: &mut Criterion,
    name: &str,
    sel: &mut dtc::dtnc::NeuralSelector<T>,
    k: &mut u32,
    e: (T, T),
    theta: impl Fn(u32) -> T,
) {
    c.bench_function(name, |b| {
        b.iter(|| {
            *k = k.wrapping_add(1);
            let th = theta(*k);
            black_box(dtc::SwitchSelector::select(sel, black_box(e.0), black_box(e.1), th, SwitchState::V0))
        })
    });
}

fn controller_parts(c: &mut Criterion) {
    let m = MotorParams::default();
    // DTNC decision: encode + 3-10-10-3 forward + threshold (committed raw network).
    let net = evtraction::models::committed(evtraction::config::DtncModel::Raw).unwrap();
    let mut sel = dtc::dtnc::NeuralSelector::new(net);
    let mut k = 0u32;
    let theta = |k: u32| (k % 628) as f64 * 0.01 - 3.1;
    dtnc_decision(c, "dtnc_decision_f64 (raw 3-10-10-3)", &mut sel, &mut k, (0.3, -0.001), theta);
    // The `fast` scheme's decision: the same network with the own eˣ kernel in the logsigs.
    let mut sel_own = dtc::dtnc::NeuralSelector::new(net);
    sel_own.set_kernels(numerics::Kernels::Own);
    let name = "dtnc_decision_f64_own_exp (raw 3-10-10-3, fast scheme)";
    dtnc_decision(c, name, &mut sel_own, &mut k, (0.3, -0.001), theta);
    let mut sel32 = dtc::dtnc::NeuralSelector::new(net.cast::<f32>());
    dtnc_decision(c, "dtnc_decision_f32 (raw 3-10-10-3)", &mut sel32, &mut k, (0.3, -0.001), |k| {
        (k % 628) as f32 * 0.01 - 3.1
    });
    // MRAS update.
    let mut mras = observer::Mras::new(observer::MrasParams::<f64>::for_motor(&m)).unwrap();
    let samples: Vec<(AlphaBeta<f64>, AlphaBeta<f64>)> = (0..1000)
        .map(|j| {
            let th = j as f64 * 6.283e-3;
            (
                AlphaBeta::new(20.0 * pmsm::Real::cos(th), 20.0 * pmsm::Real::sin(th)),
                SwitchState::ACTIVE[j % 6].voltage(400.0),
            )
        })
        .collect();
    let mut j = 0usize;
    c.bench_function("mras_update_f64", |b| {
        b.iter(|| {
            j = (j + 1) % samples.len();
            let (i, v) = samples[j];
            black_box(mras.update(black_box(i), black_box(v)))
        })
    });
    // SMC speed-loop update.
    let mut smc = dtc::SlidingModeController::<f64>::new(&SmcParams::default(), 100e-6, 65.55);
    c.bench_function("smc_update_f64", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            black_box(smc.update(black_box(400.0), 0.0, 399.0 + (k % 7) as f64 * 0.1))
        })
    });
    // MTPA: T* → ψ* (8 Newton iterations).
    let mtpa = dtc::Mtpa::<f64>::new(pmsm::MotorModel::from_motor(&m), m.i_max_a);
    c.bench_function("mtpa_flux_ref_f64", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            black_box(mtpa.flux_ref(black_box(10.0 + (k % 50) as f64)))
        })
    });
}

fn whole_test1(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10).measurement_time(Duration::from_secs(3));
    g.bench_function("test1_1s_paper_dtnc_mras", |b| {
        b.iter(|| black_box(evtraction::test1::run(evtraction::config::Test1Config::default()).unwrap().0))
    });
    let mut dtc_cfg = evtraction::config::Test1Config::default();
    dtc_cfg.control.controller = evtraction::config::ControllerKind::Dtc;
    dtc_cfg.control.speed_source = evtraction::config::SpeedSource::Encoder;
    g.bench_function("test1_1s_dtc_encoder", |b| {
        b.iter(|| black_box(evtraction::test1::run(dtc_cfg.clone()).unwrap().0))
    });
    let reference = evtraction::integrator::IntegratorConfig::reference();
    let ref_cfg = evtraction::config::Test1Config { integrator: reference, ..Default::default() };
    g.bench_function("test1_1s_paper_dtnc_mras_reference", |b| {
        b.iter(|| black_box(evtraction::test1::run(ref_cfg.clone()).unwrap().0))
    });
    // One vehicle control period (4 motors, 2 master–slave drives, coupled RK4) and 1 s of Test 2.
    let cfg2 = evtraction::test2::Test2Config::default();
    let mut sim = evtraction::test2::Test2Sim::new(cfg2).unwrap();
    sim.step_n(50_000).unwrap(); // past the launch transient
    g.bench_function("test2_control_period", |b| {
        b.iter(|| {
            if sim.step_index() + 1 >= sim.steps_total() {
                sim = evtraction::test2::Test2Sim::new(cfg2).unwrap();
            }
            sim.step().unwrap()
        })
    });
    let cfg2r = evtraction::test2::Test2Config { integrator: reference, ..cfg2 };
    let mut sim_r = evtraction::test2::Test2Sim::new(cfg2r).unwrap();
    sim_r.step_n(50_000).unwrap();
    g.bench_function("test2_control_period_reference", |b| {
        b.iter(|| {
            if sim_r.step_index() + 1 >= sim_r.steps_total() {
                sim_r = evtraction::test2::Test2Sim::new(cfg2r).unwrap();
            }
            sim_r.step().unwrap()
        })
    });
    // One shared-inverter controller (two MRAS, two flux estimators, master selection, the master's
    // SMC + MTPA + DTC), taken from Test 2 after the launch, fed a rotating current pair.
    let mut pair = sim.drive(0).expect("Test 2 has two drives").clone();
    let pair_inputs: Vec<dtc::pair::PairInputs<f64>> = (0..1000)
        .map(|k| {
            let th = 3.0 * 6.8 * 20e-6 * k as f64;
            let i = |a: f64| AlphaBeta::new(18.0 * pmsm::Real::cos(a), 18.0 * pmsm::Real::sin(a));
            dtc::pair::PairInputs {
                i_ab: [i(th + 1.9), i(th + 1.9 + 0.002)],
                theta_elec: [th, th + 0.002],
                speed_mech: [6.8, 6.8],
                speed_ref: 6.8,
                accel_ref: 0.0,
            }
        })
        .collect();
    let mut k = 0usize;
    g.bench_function("master_slave_pair_update (one inverter, two machines)", |b| {
        b.iter(|| {
            k = (k + 1) % pair_inputs.len();
            black_box(pair.update(black_box(&pair_inputs[k])))
        })
    });
    g.finish();
}

criterion_group! { name = benches; config = config(); targets = dtc_step, plant_period, plant_period_angle_addition, controller_parts, whole_test1 }
criterion_main!(benches);
