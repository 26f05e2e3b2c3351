//! One DTNC decision (encode + forward + threshold, spec motor-control §7.1) in f64 and f32, raw
//! angle (3 inputs) and sin/cos (4 inputs). Seeded inputs, short criterion config.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nn::{InitScheme, InputScaling, Mlp, SplitMix64};
use pmsm::math::Real;
use std::hint::black_box;
use std::time::Duration;

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

/// 256 seeded (e_T [N·m], e_ψ [Wb], θ_s [rad]) triples around the hysteresis bands.
fn inputs<T: Real>() -> Vec<(T, T, T)> {
    let mut g = SplitMix64::new(2024);
    (0..256)
        .map(|_| {
            let e_t = 2.0 * g.next_symmetric();
            let e_psi = 0.008 * g.next_symmetric();
            let th = core::f64::consts::PI * g.next_symmetric();
            (T::from_f64(e_t), T::from_f64(e_psi), T::from_f64(th))
        })
        .collect()
}

fn bench_one<T: Real, const NI: usize>(c: &mut Criterion, name: &str) {
    let net = Mlp::<f64, NI>::init(InitScheme::NguyenWidrow, 7, InputScaling::default())
        .expect("valid net")
        .cast::<T>();
    let xs = inputs::<T>();
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (e_t, e_psi, th) = xs[i & 255];
            i = i.wrapping_add(1);
            black_box(black_box(&net).decide(black_box(e_t), black_box(e_psi), black_box(th)))
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_one::<f64, 3>(c, "dtnc_decide_raw_f64");
    bench_one::<f32, 3>(c, "dtnc_decide_raw_f32");
    bench_one::<f64, 4>(c, "dtnc_decide_sincos_f64");
    bench_one::<f32, 4>(c, "dtnc_decide_sincos_f32");
}

criterion_group! { name = dtnc; config = config(); targets = benches }
criterion_main!(dtnc);
