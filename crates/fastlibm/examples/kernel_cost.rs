//! Instruction counts per call of the own kernels against fastlibm / libm, for
//! `valgrind --tool=callgrind`: `kernel_cost KERNEL N` evaluates KERNEL on N arguments of a fixed
//! table (N = 0 measures the set-up alone; the difference of two runs divided by N is the cost per
//! call). Kernels: exp10 (ten lanes, the DTNC layer), exp10_own, sincos, sincos_own, atan4,
//! atan4_own, atan, atan_own. `kernel_cost time` prints wall-clock ns per call of each instead
//! (a dependent chain and independent arguments).
//!
//! ```sh
//! cargo build --release -p fastlibm --example kernel_cost
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/kernel_cost sincos_own 1000000
//! ```
#![allow(missing_docs)]

use std::hint::black_box;

fn table(n: usize, lo: f64, hi: f64) -> Vec<f64> {
    let mut s = 0x1234_5678_9abc_def1u64;
    (0..n)
        .map(|_| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            lo + (hi - lo) * ((s.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

/// ns per call of `f` on a dependent chain (each argument depends on the previous result, as in
/// the simulator's plant and network) and on independent arguments; best of 7 runs of `n` calls.
fn time(name: &str, n: usize, f: impl Fn(f64) -> f64, start: f64, t: &[f64]) {
    let (mut lat, mut thr) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..7 {
        let t0 = std::time::Instant::now();
        let mut x = start;
        for _ in 0..n {
            x = start + 1e-3 * f(black_box(x));
        }
        black_box(x);
        lat = lat.min(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for j in 0..n {
            acc += f(t[j & 4095]);
        }
        black_box(acc);
        thr = thr.min(t0.elapsed().as_secs_f64() * 1e9 / n as f64);
    }
    println!("{name:<12} chained {lat:6.2} ns/call   independent {thr:6.2} ns/call");
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("time") {
        // `kernel_cost time`: wall-clock ns per call of every kernel (noisy on a loaded machine).
        let n = 2_000_000;
        let e = table(4096, -8.0, 8.0);
        let a = table(4096, 0.0, core::f64::consts::TAU);
        let w = table(4096, -3.0, 3.0);
        time(
            "exp10",
            n / 10,
            |x| fastlibm::exp::exp_lanes::<10>(core::array::from_fn(|i| x + i as f64))[9],
            -2.0,
            &e,
        );
        time(
            "exp10_own",
            n / 10,
            |x| fastlibm::own::exp_lanes::<10>(core::array::from_fn(|i| x + i as f64))[9],
            -2.0,
            &e,
        );
        time("sincos", n, |x| fastlibm::trig::sin_cos(x).1, 3.0, &a);
        time("sincos_own", n, |x| fastlibm::own::sin_cos(x).1, 3.0, &a);
        time("atan4", n / 4, |x| fastlibm::atan::atan_lanes::<4>([x, x + 0.5, x + 1.0, x + 2.0])[3], 0.3, &w);
        time(
            "atan4_own",
            n / 4,
            |x| fastlibm::own::atan_lanes::<4>([x, x + 0.5, x + 1.0, x + 2.0])[3],
            0.3,
            &w,
        );
        time("atan", n, libm::atan, 0.3, &w);
        time("atan_own", n, fastlibm::own::atan, 0.3, &w);
        return;
    }
    let kernel = args.get(1).map(String::as_str).unwrap_or("sincos_own");
    let n: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(1_000_000);
    // 4096 arguments, reused: the DTNC's pre-activations, wrapped electrical angles, slips.
    let (lo, hi) = match kernel {
        k if k.starts_with("exp") => (-8.0, 8.0),
        k if k.starts_with("sincos") => (0.0, core::f64::consts::TAU),
        _ => (-3.0, 3.0),
    };
    let t = table(4096, lo, hi);
    let mut acc = 0.0;
    let calls = match kernel {
        "exp10" | "exp10_own" => n / 10,
        "atan4" | "atan4_own" => n / 4,
        _ => n,
    };
    for j in 0..calls {
        let i = (j * 16) % 4080;
        let x = black_box(&t[i..i + 16]);
        acc += match kernel {
            "exp10" => fastlibm::exp::exp_lanes::<10>(x[..10].try_into().unwrap())[j % 10],
            "exp10_own" => fastlibm::own::exp_lanes::<10>(x[..10].try_into().unwrap())[j % 10],
            "sincos" => fastlibm::trig::sin_cos(x[0]).1,
            "sincos_own" => fastlibm::own::sin_cos(x[0]).1,
            "atan4" => fastlibm::atan::atan_lanes::<4>(x[..4].try_into().unwrap())[j % 4],
            "atan4_own" => fastlibm::own::atan_lanes::<4>(x[..4].try_into().unwrap())[j % 4],
            "atan" => libm::atan(x[0]),
            "atan_own" => fastlibm::own::atan(x[0]),
            other => panic!("unknown kernel {other}"),
        };
    }
    println!("{kernel} {n} {acc}");
}
