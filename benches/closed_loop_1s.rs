//! The full closed loop per control period, timed: 1 s of Test 1 with the conventional DTC and the
//! encoder (plant + flux/torque estimator + SMC speed loop + MTPA + hysteresis table, 50 000
//! periods of 20 µs), the evtraction side of the closed-loop row of the peer comparison
//! `benches/peers/gem_vs_evtraction.sh`. Prints one JSON line: best wall time of `--repeats` runs,
//! periods/s and the run's digest.
//!
//! `--scheme fast|reference|fast-rk6` picks the integration scheme (default `fast`; `fast-rk6`:
//! `fast` with one RK6 step per period, `integrator.method = "rk6"`, `n_sub = 1`, the gymnasium
//! environments' default); `--trace-off` skips recording the trace rows and their digest and the
//! scenario metrics (what an agent stepping the plant would pay); `--steps N` runs the first N
//! periods only.
//!
//! `cargo run --release -p evtraction-benches --example closed_loop_1s -- [--scheme S] [--repeats N] [--trace-off]`
#![allow(missing_docs)]

use evtraction::config::{ControllerKind, SpeedSource, Test1Config};
use evtraction::integrator::{IntegratorConfig, Method};
use evtraction::test1::Test1Sim;
use std::time::Instant;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned()
}

fn main() {
    let scheme = arg("--scheme").unwrap_or_else(|| "fast".into());
    let repeats: u32 = arg("--repeats").map(|v| v.parse().expect("--repeats N")).unwrap_or(5).max(1);
    let trace_off = std::env::args().any(|a| a == "--trace-off");
    let mut cfg = Test1Config::default();
    cfg.control.controller = ControllerKind::Dtc;
    cfg.control.speed_source = SpeedSource::Encoder;
    cfg.integrator = match scheme.as_str() {
        "fast" => IntegratorConfig::default(),
        "reference" => IntegratorConfig::reference(),
        "fast-rk6" => IntegratorConfig { method: Method::Rk6, n_sub: 1, ..IntegratorConfig::default() },
        other => panic!("--scheme fast|reference|fast-rk6, got {other}"),
    };
    let mut best = f64::INFINITY;
    let mut digest = String::new();
    let mut steps = 0;
    let mut speed = 0.0;
    for _ in 0..repeats {
        let mut sim = Test1Sim::new(cfg.clone()).expect("the DTC + encoder configuration is valid");
        if trace_off {
            sim.set_trace_off();
            sim.set_metrics_off();
        }
        steps = arg("--steps").map(|v| v.parse().expect("--steps N")).unwrap_or(sim.steps_total());
        let t = Instant::now();
        for _ in 0..steps {
            sim.step().expect("Test 1 does not diverge");
        }
        best = best.min(t.elapsed().as_secs_f64());
        speed = sim.plant_state().speed_mech;
        digest = sim.metrics().trace_sha256;
    }
    println!(
        "{{\"engine\":\"evtraction\",\"solver\":\"closed-loop-{scheme}\",\"steps\":{steps},\"seconds\":{best:.6},\
\"steps_per_s\":{:.1},\"final_speed_mech\":{speed:.6},\"trace\":{},\"trace_sha256\":\"{digest}\"}}",
        steps as f64 / best,
        !trace_off
    );
}
