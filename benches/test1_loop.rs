//! Runs Test 1 (paper configuration, 1 s) `--repeats N` times without writing outputs and prints
//! the digest: a target for `perf record` / `valgrind --tool=callgrind` (spec of the run: the
//! defaults of `Test1Config`; `--reference` for the `reference` integration scheme, `--dtc` for the
//! conventional DTC with the encoder). `--env N` instead takes N steps of the gymnasium
//! environment's Rust core (`Test1Env` with the Python environments' defaults: DTC references,
//! encoder, one RK6 step per period, trace and metrics off) with a fixed cycle of switch
//! actions, writing each normalised observation as `VectorEnv` does, and prints the summed reward
//! and observations: the target for profiling an environment step.

use evtraction::external::Action;
use evtraction::external::env::{EnvSettings, GymEnv, Test1Env};

/// `n` environment steps with the actions 1, 2, …, 7, 0, 1, … (reset at episode ends).
fn env_loop(n: u64) -> f64 {
    let cfg = evtraction_benches::env_test1_config();
    let mut e = Test1Env::new(cfg, None, EnvSettings::test1()).expect("the configuration is valid");
    e.reset(0).expect("resets");
    let (mut sum, mut obs) = (0.0, [0f32; Test1Env::OBS_LEN]);
    for i in 0..n {
        let r = e.step(Action::switch(((i + 1) % 8) as u8).expect("0..7")).expect("steps");
        e.write_obs(&mut obs);
        sum += r.reward + obs.iter().map(|&x| f64::from(x)).sum::<f64>();
        if r.terminated || r.truncated {
            e.reset(i).expect("resets");
        }
    }
    sum
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut repeats = 1u32;
    let mut cfg = evtraction::config::Test1Config::default();
    let mut env_steps = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeats" => {
                repeats =
                    args.next().and_then(|n| n.parse().ok()).expect("--repeats takes a positive integer")
            }
            "--reference" => cfg.integrator = evtraction::integrator::IntegratorConfig::reference(),
            "--dtc" => {
                cfg.control.controller = evtraction::config::ControllerKind::Dtc;
                cfg.control.speed_source = evtraction::config::SpeedSource::Encoder;
            }
            "--env" => {
                env_steps = Some(args.next().and_then(|n| n.parse().ok()).expect("--env takes a step count"))
            }
            _ => {
                eprintln!("usage: test1_loop [--repeats N] [--reference] [--dtc] | --env N");
                std::process::exit(2);
            }
        }
    }
    if let Some(n) = env_steps {
        println!("{}", env_loop(n));
        return;
    }
    for _ in 0..repeats.max(1) {
        let (m, _) = evtraction::test1::run(cfg.clone()).expect("the configuration is valid");
        println!("{}", m.trace_sha256);
    }
}
