//! Criterion bench of one vehicle right-hand-side evaluation (spec vehicle §7: "a few hundred
//! flops"), at a seeded mid-turn state of Test 2-HS.

use core::hint::black_box;
use core::time::Duration;
use criterion::{Criterion, criterion_group, criterion_main};
use vehicle::{Inputs, Params, State, rhs, rk4_step};

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

fn turning_state(p: &Params) -> (State, Inputs) {
    let mut s = State::rolling(p, 20.0);
    s.vy = -0.105;
    s.r = 0.087;
    s.ax_f = 0.08;
    s.ay_f = 1.74;
    s.wheel_speed = [68.3, 68.2, 67.9, 67.8];
    (s, Inputs::from_steering(p, 0.02, [23.0, 18.0, 22.0, 17.0]))
}

fn bench(c: &mut Criterion) {
    let p = Params::paper();
    let (s, inp) = turning_state(&p);
    c.bench_function("vehicle_rhs", |b| b.iter(|| rhs(black_box(&p), black_box(&s), black_box(&inp))));
    c.bench_function("vehicle_rk4_step", |b| {
        b.iter(|| rk4_step(black_box(&p), black_box(&s), black_box(&inp), black_box(1e-4)))
    });
}

criterion_group! { name = benches; config = config(); targets = bench }
criterion_main!(benches);
