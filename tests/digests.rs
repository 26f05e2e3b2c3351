//! The four full-length runs the project ships, pinned: under the `reference` integrator their
//! trace digests (full 64 hex) and every number of their `metrics.json`, bit for bit, against
//! `tests/golden/*.metrics.json`; under the default `fast` integrator their digests.
//!
//! A change that moves a digest says why in its commit. The metrics files were written by
//! `sim-cli` before the architecture rework; the metrics must never move with a refactoring
//! (only `trace_sha256` is excluded from that comparison: the trace schema is allowed to move
//! once, with a reason, and is pinned by [`DIGESTS`]).

use evtraction::config::{ControllerKind, SpeedSource, Test1Config};
use evtraction::integrator::{IntegratorConfig, Scheme};
use evtraction::test1;
use serde_json::Value;

/// `reference` integrator (the v1.1 scheme): (name, sha256 of the full trace byte stream).
const DIGESTS: [(&str, &str); 4] = [
    ("test1_paper", "49798fdd72e658c36b5e8545d7c217ac7b21df44dc7d906d1548b2c683fc3726"),
    ("test1_dtc_encoder", "0eddcfac3d1cb4d96ba6e3574941bf75478c080d9bb091f21b28288c58b66ff9"),
    ("test2_paper", "146137abcc26045442b97ff6d93e2eb102dd0fca98551a28bca3d5fea2fdf253"),
    ("test2_hs", "e98c02d58bbe615361b1a5e05af19859d2ea92dff0cea7afa5884c8b120cd1f9"),
];

/// `fast` integrator (the default): (name, sha256 of the full trace byte stream). Its metrics are
/// held to the spec's tolerances of `reference` in `tests/integrator.rs`.
pub(crate) const DIGESTS_FAST: [(&str, &str); 4] = [
    ("test1_paper", "359b995b68896397b5f9af10b63eaca5bffc7209a38df025e25207d3c97b9ce8"),
    ("test1_dtc_encoder", "5c60a691d330c3b64b46ff08167ed1ba03d0be08dc6bcafe45037719e059e2b2"),
    ("test2_paper", "b58ac269d825fe5187108d8b09100f702395c62eb5c1fa6e5260e4bf3e0ef1c8"),
    ("test2_hs", "55a0a5efe49b820b8345fdf5d618f93e34f513249befbaabde1182675c0e99d0"),
];

fn pinned(name: &str, scheme: Scheme) -> &'static str {
    let table = match scheme {
        Scheme::Reference => &DIGESTS,
        Scheme::Fast => &DIGESTS_FAST,
    };
    table.iter().find(|(n, _)| *n == name).map(|(_, d)| *d).expect("pinned name")
}

/// The golden metrics of `name` (written by the `reference` integrator).
pub(crate) fn golden(name: &str) -> Value {
    let path = format!("{}/golden/{name}.metrics.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).expect("golden metrics parse")
}

/// Walks two JSON trees and lists every path where they differ (numbers compared by bits).
fn diff(path: &str, got: &Value, want: &Value, out: &mut Vec<String>) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            for k in w.keys().chain(g.keys().filter(|k| !w.contains_key(*k))) {
                if k == "trace_sha256" {
                    continue;
                }
                let (a, b) = (g.get(k).unwrap_or(&Value::Null), w.get(k).unwrap_or(&Value::Null));
                diff(&format!("{path}.{k}"), a, b, out);
            }
        }
        (Value::Array(g), Value::Array(w)) if g.len() == w.len() => {
            for (i, (a, b)) in g.iter().zip(w).enumerate() {
                diff(&format!("{path}[{i}]"), a, b, out);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if x.to_bits() != y.to_bits() {
                out.push(format!("{path}: {x:e} != {y:e}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => out.push(format!("{path}: {a} != {b}")),
    }
}

fn check(name: &str, metrics: &impl serde::Serialize, digest: &str) {
    let got = serde_json::to_value(metrics).unwrap();
    let mut out = Vec::new();
    diff(name, &got, &golden(name), &mut out);
    assert!(out.is_empty(), "metrics moved:\n{}", out.join("\n"));
    assert_eq!(digest, pinned(name, Scheme::Reference), "{name}: trace digest moved");
}

/// The paper configuration of Test 1 under `integrator`.
pub(crate) fn test1_paper(integrator: IntegratorConfig) -> Test1Config {
    Test1Config { integrator, ..Test1Config::default() }
}

/// Test 1 with conventional DTC and the encoder under `integrator`.
pub(crate) fn test1_dtc_encoder(integrator: IntegratorConfig) -> Test1Config {
    let mut c = test1_paper(integrator);
    c.control.controller = ControllerKind::Dtc;
    c.control.speed_source = SpeedSource::Encoder;
    c
}

#[test]
fn test1_paper_configuration_is_pinned() {
    let (m, _) = test1::run(test1_paper(IntegratorConfig::reference())).unwrap();
    check("test1_paper", &m, &m.trace_sha256);
}

#[test]
fn test1_dtc_encoder_is_pinned() {
    let (m, _) = test1::run(test1_dtc_encoder(IntegratorConfig::reference())).unwrap();
    check("test1_dtc_encoder", &m, &m.trace_sha256);
}

#[test]
fn test2_paper_is_pinned() {
    let (m, _) = crate::test2::paper_reference();
    check("test2_paper", m, &m.trace_sha256);
}

#[test]
fn test2_hs_is_pinned() {
    let (m, _) = crate::test2::hs_reference();
    check("test2_hs", m, &m.trace_sha256);
}

#[test]
fn the_default_scheme_is_fast_and_its_digests_are_pinned() {
    assert_eq!(Test1Config::default().integrator.scheme, Scheme::Fast);
    let fast = IntegratorConfig::default();
    let (a, _) = test1::run(test1_paper(fast)).unwrap();
    let (b, _) = test1::run(test1_dtc_encoder(fast)).unwrap();
    let (c, _) = crate::test2::paper();
    let (d, _) = crate::test2::hs();
    let got = [&a.trace_sha256, &b.trace_sha256, &c.trace_sha256, &d.trace_sha256];
    for ((name, _), g) in DIGESTS_FAST.iter().zip(got) {
        assert_eq!(g.as_str(), pinned(name, Scheme::Fast), "{name}: fast-scheme digest moved");
        assert_ne!(g.as_str(), pinned(name, Scheme::Reference), "{name}: fast = reference?");
    }
}
