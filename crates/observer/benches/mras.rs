//! One `Mras::update` (spec motor-control §5) in f64 and f32, default configuration, plus the exact
//! ZOH option. Inputs: a fixed, precomputed table of 1024 samples of a 45 A / 190 V vector pair
//! turning at 1200 rad/s electrical (400 rad/s mechanical), so no RNG is needed.

use criterion::{Criterion, criterion_group, criterion_main};
use observer::{Discretisation, Mras, MrasParams};
use pmsm::frames::inv_park;
use pmsm::{AlphaBeta, Dq, Real};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 1024;

fn inputs<T: Real>() -> Vec<(AlphaBeta<T>, AlphaBeta<T>)> {
    let c = |x: AlphaBeta<f64>| AlphaBeta::new(T::from_f64(x.alpha), T::from_f64(x.beta));
    (0..N)
        .map(|k| {
            let th = 1200.0 * 20e-6 * k as f64;
            (c(inv_park(Dq::new(-20.0, 40.0), th)), c(inv_park(Dq::new(-59.4, 182.6), th - 0.012)))
        })
        .collect()
}

fn bench_update<T: Real>(c: &mut Criterion, name: &str, params: MrasParams<T>) {
    let data = inputs::<T>();
    let mut m = Mras::new(params).unwrap();
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (i, v) = data[k & (N - 1)];
            k = k.wrapping_add(1);
            black_box(m.update(black_box(i), black_box(v)))
        })
    });
}

/// Four independent observers updated in turn, as Test 2 runs them (one per wheel motor): one
/// update's latency chain (ω̂ → sin/cos of the next angle → the next update's error) overlaps with
/// the others'. Criterion reports the time of the four updates.
fn bench_four<T: Real>(c: &mut Criterion, name: &str, params: MrasParams<T>) {
    let data = inputs::<T>();
    let mut m: [Mras<T>; 4] = core::array::from_fn(|_| Mras::new(params).unwrap());
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (i, v) = data[k & (N - 1)];
            k = k.wrapping_add(1);
            let i = black_box(i);
            let v = black_box(v);
            [m[0].update(i, v), m[1].update(i, v), m[2].update(i, v), m[3].update(i, v)]
                .map(|e| black_box(e).speed_elec)
        })
    });
}

fn mras(c: &mut Criterion) {
    let p = MrasParams::<f64> { speed_elec0: 1200.0, ..Default::default() };
    bench_update(c, "mras_update_f64", p);
    bench_update(c, "mras_update_f32", p.cast::<f32>());
    bench_update(c, "mras_update_f64_zoh", MrasParams { discretisation: Discretisation::ExactZoh, ..p });
    bench_four(c, "mras_update_f64_x4 (four observers, as in Test 2)", p);
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

criterion_group! { name = benches; config = config(); targets = mras }
criterion_main!(benches);
