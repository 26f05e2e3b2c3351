//! fastlibm's atan lanes, sin, sin_cos and their lane versions against the libm calls they
//! replace, on the argument ranges of the simulator. Each iteration evaluates a fixed table of
//! 1024 arguments in batches of 4 (the four wheels / motors), so the time per call is the reported
//! time / 1024. Tables:
//!
//! * `*_small`: slowly varying values in ±0.4 (slip ratios, slip angles, Magic-Formula sin
//!   arguments at small slip: atan without reduction, sin/cos without reduction);
//! * `*_wide`: uniform random in ±3 (all atan intervals, sin quadrants 0–2, unpredictable branches);
//! * `motor_ramp`: four motor electrical angles advancing by ~0.3 rad per call from ~2000 rad (the
//!   medium reduction, quadrants changing regularly);
//! * `motor_random`: uniform random in [0, 6000) rad.

use core::hint::black_box;
use core::time::Duration;
use criterion::{Criterion, criterion_group, criterion_main};

const N: usize = 1024;

fn config() -> Criterion {
    Criterion::default().warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(1))
}

/// xorshift64* uniform in [0, 1).
fn rng(s: &mut u64) -> f64 {
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    (s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
}

fn random(seed: u64, lo: f64, hi: f64) -> Vec<[f64; 4]> {
    let mut s = seed;
    (0..N / 4).map(|_| core::array::from_fn(|_| lo + (hi - lo) * rng(&mut s))).collect()
}

fn small() -> Vec<[f64; 4]> {
    (0..N / 4).map(|k| core::array::from_fn(|i| 0.4 * libm::sin(0.01 * k as f64 + 1.3 * i as f64))).collect()
}

fn motor_ramp() -> Vec<[f64; 4]> {
    (0..N / 4).map(|k| core::array::from_fn(|i| 2000.0 + 0.3 * k as f64 + 0.7 * i as f64)).collect()
}

fn bench(c: &mut Criterion) {
    let tables = [
        ("small", small()),
        ("wide", random(1, -3.0, 3.0)),
        ("motor_ramp", motor_ramp()),
        ("motor_random", random(3, 0.0, 6000.0)),
    ];
    for (name, data) in &tables[..2] {
        c.bench_function(&format!("atan_1024_{name}/libm"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(x.map(libm::atan));
                }
            })
        });
        c.bench_function(&format!("atan_1024_{name}/fastlibm_lanes4"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(fastlibm::atan::atan_lanes(*x));
                }
            })
        });
    }
    for (name, data) in &tables {
        c.bench_function(&format!("sin_1024_{name}/libm"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(x.map(libm::sin));
                }
            })
        });
        c.bench_function(&format!("sin_1024_{name}/fastlibm"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(x.map(fastlibm::trig::sin));
                }
            })
        });
        c.bench_function(&format!("sin_1024_{name}/fastlibm_lanes4"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(fastlibm::trig::sin_lanes(*x));
                }
            })
        });
        c.bench_function(&format!("sincos_1024_{name}/libm"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(x.map(libm::sincos));
                }
            })
        });
        c.bench_function(&format!("sincos_1024_{name}/fastlibm"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(x.map(fastlibm::trig::sin_cos));
                }
            })
        });
        c.bench_function(&format!("sincos_1024_{name}/fastlibm_lanes4"), |b| {
            b.iter(|| {
                for x in black_box(data) {
                    black_box(fastlibm::trig::sin_cos_lanes(*x));
                }
            })
        });
    }
}

criterion_group! { name = benches; config = config(); targets = bench }
criterion_main!(benches);
