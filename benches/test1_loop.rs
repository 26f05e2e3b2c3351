//! Runs Test 1 (paper configuration, 1 s) `--repeats N` times without writing outputs and prints
//! the digest: a target for `perf record` / `valgrind --tool=callgrind` (spec of the run: the
//! defaults of `Test1Config`; `--reference` for the `reference` integration scheme, `--dtc` for the
//! conventional DTC with the encoder).

fn main() {
    let mut args = std::env::args().skip(1);
    let mut repeats = 1u32;
    let mut cfg = evtraction::config::Test1Config::default();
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
            _ => {
                eprintln!("usage: test1_loop [--repeats N] [--reference] [--dtc]");
                std::process::exit(2);
            }
        }
    }
    for _ in 0..repeats.max(1) {
        let (m, _) = evtraction::test1::run(cfg.clone()).expect("the configuration is valid");
        println!("{}", m.trace_sha256);
    }
}
