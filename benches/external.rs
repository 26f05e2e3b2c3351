//! Benchmarks of the external-control door: snapshot (clone) and snapshot + restore of Test 1
//! with the trace off, one environment step, and Test 2's snapshot.
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use evtraction::external::env::{EnvSettings, GymEnv, Test1Env};
use evtraction::external::{Action, ExternalTest1, ExternalTest2};
use std::hint::black_box;
use std::time::Duration;

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20)
}

fn test1_cfg() -> evtraction::config::Test1Config {
    evtraction::config::load_test1("", &[]).expect("defaults")
}

fn snapshots(c: &mut Criterion) {
    let mut sim = evtraction::test1::Test1Sim::new(test1_cfg()).expect("valid");
    sim.set_trace_off();
    let mut x = ExternalTest1::new(sim);
    for k in 0..500u64 {
        x.step(Some(Action::switch((k % 8) as u8).expect("0..7"))).expect("runs");
    }
    let snap = x.clone();
    c.bench_function("test1 snapshot (clone), trace off", |b| b.iter(|| black_box(x.clone())));
    c.bench_function("test1 snapshot + restore, trace off", |b| {
        b.iter(|| {
            let s = black_box(&x).clone();
            x = black_box(&snap).clone();
            black_box(s)
        })
    });
    let mut v = evtraction::test2::Test2Sim::new(evtraction::test2::load_config("", &[]).expect("defaults"))
        .expect("valid");
    v.set_trace_off();
    let mut y = ExternalTest2::new(v);
    y.step(None).expect("runs");
    c.bench_function("test2 snapshot (clone), trace off", |b| b.iter(|| black_box(y.clone())));
}

fn env_step(c: &mut Criterion) {
    let cfg = evtraction_benches::env_test1_config();
    let mut e = Test1Env::new(cfg, None, EnvSettings::test1()).expect("valid");
    e.reset(0).expect("resets");
    let mut k = 0u8;
    c.bench_function("test1 env step (DTC references, encoder, RK6 x 1)", |b| {
        b.iter(|| {
            k = (k + 1) % 8;
            let r = e.step(Action::switch(k).expect("0..7")).expect("steps");
            if r.terminated || r.truncated {
                e.reset(u64::from(k)).expect("resets");
            }
            black_box(r)
        })
    });
}

criterion_group! { name = benches; config = config(); targets = snapshots, env_step }
criterion_main!(benches);
