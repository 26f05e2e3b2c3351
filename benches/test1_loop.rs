//! Runs Test 1 (paper configuration, 1 s) `--repeats N` times without writing outputs and prints
//! the digest: a target for `perf record` / `valgrind --tool=callgrind` (spec of the run: the
//! defaults of `Test1Config`).

fn main() {
    let mut args = std::env::args().skip(1);
    let mut repeats = 1u32;
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("--repeats", Some(n)) => repeats = n.parse().expect("--repeats takes a positive integer"),
            _ => {
                eprintln!("usage: test1_loop [--repeats N]");
                std::process::exit(2);
            }
        }
    }
    for _ in 0..repeats.max(1) {
        let (m, _) = evtraction::test1::run(evtraction::config::Test1Config::default())
            .expect("default config is valid");
        println!("{}", m.trace_sha256);
    }
}
