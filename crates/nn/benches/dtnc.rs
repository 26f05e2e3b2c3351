//! One forward pass of the DTNC nets (spec motor-control §7.1) in f64 and f32, 3 inputs (raw
//! angle) and 4 inputs (sin/cos), on seeded normalised inputs; short criterion config. The whole
//! decision (encode + forward + threshold) is benchmarked in `benches/drive.rs`.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use nn::{InitScheme, InputScaling, Mlp, SplitMix64};
use numerics::Real;
use std::hint::black_box;
use std::time::Duration;

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

/// 256 seeded normalised input vectors in [−1, 1)^NI.
fn inputs<T: Real, const NI: usize>() -> Vec<[T; NI]> {
    let mut g = SplitMix64::new(2024);
    (0..256).map(|_| core::array::from_fn(|_| T::from_f64(g.next_symmetric()))).collect()
}

fn bench_one<T: Real, const NI: usize>(c: &mut Criterion, name: &str) {
    let net = Mlp::<f64, NI>::init(InitScheme::NguyenWidrow, 7, InputScaling::default())
        .expect("valid net")
        .cast::<T>();
    let xs = inputs::<T, NI>();
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let x = xs[i & 255];
            i = i.wrapping_add(1);
            black_box(black_box(&net).forward(black_box(x)))
        })
    });
}

fn benches(c: &mut Criterion) {
    bench_one::<f64, 3>(c, "mlp_forward_raw_f64");
    bench_one::<f32, 3>(c, "mlp_forward_raw_f32");
    bench_one::<f64, 4>(c, "mlp_forward_sincos_f64");
    bench_one::<f32, 4>(c, "mlp_forward_sincos_f32");
}

criterion_group! { name = dtnc; config = config(); targets = benches }
criterion_main!(dtnc);
