//! Property-based fuzzing (proptest, stable toolchain) of the three documents a user hands the
//! engine: the scenario config (TOML text with `--set` overrides), the DTNC weights document
//! (JSON) and the sweep file (TOML). Inputs are generated from the known config keys with hostile
//! values (NaN, ±inf, huge, negative, wrong types, unknown keys) and by byte mutations of the
//! committed corpus in `tests/fuzz-corpus/`, which is also replayed as regression seeds.
//!
//! Properties: nothing panics (a panic is a crash; proptest reports and shrinks it); an accepted
//! config is a fixed point of `effective_config` and has a size estimate; a weights document with
//! a changed weight and the old content hash is refused; an accepted sweep has at most
//! `max_cases` cases, each with a valid config. Every target prints its execution count.
//! `EVTRACTION_FUZZ_CASES` sets the generated cases per target (default 30 000).

use evtraction::config::{parse_override, set_dotted};
use evtraction::limits;
use evtraction::scenario;
use evtraction::sweep::SweepSpec;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

const SCENARIOS: [&str; 3] = ["test1", "test2", "open-loop"];

fn corpus(kind: &str) -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus").join(kind);
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "empty corpus {}", dir.display());
    v
}

fn cases() -> u32 {
    std::env::var("EVTRACTION_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(30_000)
}

/// Every dotted key of a table (leaves only).
fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(s) => leaves(&key, s, out),
            _ => out.push(key),
        }
    }
}

/// The keys of every scenario's effective config, the limits, and some that exist nowhere.
fn known_keys() -> Vec<String> {
    let mut keys = Vec::new();
    for s in SCENARIOS {
        let t: toml::Table = scenario::effective_config(s, "", &[]).unwrap().parse().unwrap();
        leaves("", &t, &mut keys);
    }
    keys.extend(
        ["limits.max_steps", "limits.max_cases", "limits.max_trace_mb", "motor.preset"].map(String::from),
    );
    keys.extend(["bogus", "motor.bogus", "control.smc", "scenario", "a..b", ".x", "x."].map(String::from));
    keys.sort();
    keys.dedup();
    keys
}

fn word() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "dtc",
        "dtnc",
        "ann_pwm",
        "mras",
        "encoder",
        "paper",
        "hs",
        "raw",
        "sin_cos",
        "step",
        "ramp",
        "pure",
        "hybrid",
        "classic",
        "min_switching",
        "f32",
        "f64",
        "table1_stated",
        "table1_reproduce",
        "",
        "x",
        "nan",
        "inf",
        "1e309",
        "\u{0}",
        "é",
    ])
    .prop_map(String::from)
}

fn number() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        any::<f64>().prop_map(toml::Value::Float),
        prop::sample::select(vec![
            0.0,
            -0.0,
            1e-300,
            -1.0,
            1e-9,
            2e-5,
            0.5,
            1.0,
            24.0,
            200.0,
            1e4,
            1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ])
        .prop_map(toml::Value::Float),
        any::<i64>().prop_map(toml::Value::Integer),
        (0i64..20).prop_map(toml::Value::Integer),
    ]
}

fn value() -> impl Strategy<Value = toml::Value> {
    let leaf = prop_oneof![
        4 => number(),
        2 => word().prop_map(toml::Value::String),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            prop::collection::btree_map("[a-z_]{1,6}", inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

fn key(keys: &[String]) -> impl Strategy<Value = String> + use<> {
    prop_oneof![9 => prop::sample::select(keys.to_vec()), 1 => "[a-z._]{0,12}"]
}

/// A TOML text: known keys with hostile values, as a table.
fn config_text(keys: &[String]) -> impl Strategy<Value = String> + use<> {
    prop::collection::vec((key(keys), value()), 0..6).prop_map(|kv| {
        let mut t = toml::Table::new();
        for (k, v) in kv {
            let _ = set_dotted(&mut t, &k, v);
        }
        toml::to_string(&t).unwrap_or_default()
    })
}

/// Byte-level mutations of a seed: insertions, deletions, truncation, duplicated spans.
fn mutated(seeds: Vec<String>) -> impl Strategy<Value = String> {
    (
        prop::sample::select(seeds),
        prop::collection::vec((any::<u8>(), any::<prop::sample::Index>(), any::<u8>()), 0..6),
    )
        .prop_map(|(seed, edits)| {
            let mut b = seed.into_bytes();
            for (op, at, byte) in edits {
                if b.is_empty() {
                    b.push(byte);
                    continue;
                }
                let i = at.index(b.len());
                match op % 4 {
                    0 => {
                        const PUNCT: &[u8] = b"=[]{}\".,#\n0e9-";
                        b.insert(i, PUNCT[byte as usize % PUNCT.len()])
                    }
                    1 => {
                        b.remove(i);
                    }
                    2 => b.truncate(i),
                    _ => {
                        let span: Vec<u8> = b[i..(i + byte as usize % 32).min(b.len())].to_vec();
                        b.splice(i..i, span);
                    }
                }
            }
            String::from_utf8_lossy(&b).into_owned()
        })
}

fn overrides(keys: &[String]) -> impl Strategy<Value = Vec<String>> + use<> {
    prop::collection::vec(
        prop_oneof![
            (key(keys), value()).prop_map(|(k, v)| format!("{k}={v}")),
            (key(keys), word()).prop_map(|(k, w)| format!("{k}={w}")),
            "[ -~]{0,24}",
        ],
        0..4,
    )
}

/// The config property (see the module doc). Returns whether some scenario accepted the input.
fn check_config(text: &str, sets: &[String]) -> bool {
    let mut ov = Vec::new();
    for s in sets {
        if let Ok(o) = parse_override(s) {
            ov.push(o);
        }
    }
    let Ok((text, ov, lim)) = limits::split(text, &ov, limits::Limits::default()) else { return false };
    let mut accepted = false;
    for s in SCENARIOS {
        if let Ok(eff) = scenario::effective_config(s, &text, &ov) {
            accepted = true;
            let again = scenario::effective_config(s, &eff, &[]).expect("an effective config is valid");
            assert_eq!(again, eff, "{s}: the effective config is not a fixed point");
            let e = limits::estimate(s, &eff, &[]).expect("an effective config has an estimate");
            let _ = e.check(&lim);
        }
    }
    accepted
}

fn weights_changed(doc: &serde_json::Value, w: f64) -> Option<String> {
    let mut d = doc.clone();
    let cell = d.pointer_mut("/layers/1/weights/3/4")?;
    if cell.as_f64() == Some(w) {
        return None;
    }
    *cell = serde_json::Number::from_f64(w).map(serde_json::Value::Number)?;
    Some(d.to_string())
}

/// The weights property: parse never panics; a weight changed under the old hash is refused.
fn check_weights(text: &str) -> bool {
    let ok = evtraction::models::parse(text).is_ok();
    if ok
        && let Ok(doc) = serde_json::from_str::<serde_json::Value>(text)
        && let Some(t) = weights_changed(&doc, 0.123_456_789)
    {
        assert!(evtraction::models::parse(&t).is_err(), "a changed weight passed the content hash");
    }
    ok
}

/// The sweep property: an accepted sweep is within its case limit and every case is valid.
fn check_sweep(text: &str) -> bool {
    let Ok(spec) = SweepSpec::from_toml(text) else { return false };
    let Ok(n) = spec.validate() else { return false };
    assert!(n as u64 <= spec.limits.max_cases && n as u128 == spec.case_count());
    for case in spec.cases() {
        scenario::effective_config(&spec.scenario, &spec.base, &case).expect("a validated case is valid");
    }
    true
}

/// Runs `strategy` through `check` for [`cases`] cases and reports the figures.
fn fuzz<S: Strategy>(name: &str, strategy: S, check: impl Fn(&S::Value) -> bool) {
    let execs = AtomicU64::new(0);
    let accepted = AtomicU64::new(0);
    let t0 = Instant::now();
    let persistence = FileFailurePersistence::Direct(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fuzz-corpus/regressions.txt"
    ));
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        max_shrink_iters: 2000,
        failure_persistence: Some(Box::new(persistence)),
        ..Config::default()
    });
    let r = runner.run(&strategy, |v| {
        execs.fetch_add(1, Ordering::Relaxed);
        if check(&v) {
            accepted.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    });
    let secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "fuzz {name}: {} executions, {} accepted, crashes {}, {secs:.1} s",
        execs.load(Ordering::Relaxed),
        accepted.load(Ordering::Relaxed),
        u32::from(r.is_err())
    );
    if let Err(e) = r {
        panic!("fuzz {name}: {e}");
    }
}

#[test]
fn fuzz_config_with_overrides() {
    let keys = known_keys();
    let seeds: Vec<String> = corpus("config").into_iter().map(|(_, t)| t).collect();
    let text = prop_oneof![config_text(&keys), mutated(seeds)];
    fuzz("config+--set", (text, overrides(&keys)), |(t, o)| check_config(t, o));
}

#[test]
fn fuzz_weights_document() {
    let seeds: Vec<String> = corpus("weights").into_iter().map(|(_, t)| t).collect();
    let raw: serde_json::Value = serde_json::from_str(evtraction::models::RAW_JSON).unwrap();
    let numeric = (
        prop::sample::select(vec![
            "/layers/0/weights/0/0",
            "/layers/2/bias/1",
            "/input/h_torque_nm",
            "/topology/inputs",
            "/version",
        ]),
        value(),
    )
        .prop_map(move |(ptr, v)| {
            let mut d = raw.clone();
            if let (Some(cell), Ok(j)) = (d.pointer_mut(ptr), serde_json::to_value(&v)) {
                *cell = j;
            }
            d.to_string()
        });
    fuzz("weights", prop_oneof![mutated(seeds), numeric], |t| check_weights(t));
}

#[test]
fn fuzz_sweep_file() {
    let keys = known_keys();
    let seeds: Vec<String> = corpus("sweep").into_iter().map(|(_, t)| t).collect();
    let structured = (
        prop::sample::select(vec!["test1", "test2", "open-loop", "nope"]),
        config_text(&keys),
        prop::collection::btree_map(key(&keys), prop::collection::vec(value(), 0..3), 0..3),
        prop::option::of(0u64..5),
    )
        .prop_map(|(sc, base, grid, max_cases)| {
            let mut t = toml::Table::new();
            t.insert("scenario".into(), toml::Value::String(sc.into()));
            if let Ok(b) = base.parse::<toml::Table>() {
                t.insert("base".into(), toml::Value::Table(b));
            }
            let g: toml::Table = grid.into_iter().map(|(k, v)| (k, toml::Value::Array(v))).collect();
            t.insert("grid".into(), toml::Value::Table(g));
            if let Some(m) = max_cases {
                let mut l = toml::Table::new();
                l.insert("max_cases".into(), toml::Value::Integer(m as i64));
                t.insert("limits".into(), toml::Value::Table(l));
            }
            toml::to_string(&t).unwrap_or_default()
        });
    fuzz("sweep", prop_oneof![structured, mutated(seeds)], |t| check_sweep(t));
}

/// The committed corpus, replayed as regression seeds (each must pass the properties; the
/// accepted ones are the valid seeds, the rest must be refused without a panic).
#[test]
fn corpus_seeds_replay() {
    let mut n = 0;
    for (name, text) in corpus("config") {
        let accepted = check_config(&text, &[]);
        assert_eq!(accepted, !name.starts_with("hostile"), "config/{name}");
        n += 1;
    }
    for (name, text) in corpus("weights") {
        assert_eq!(check_weights(&text), name == "raw.json", "weights/{name}");
        n += 1;
    }
    for (name, text) in corpus("sweep") {
        assert_eq!(check_sweep(&text), name == "basic.toml", "sweep/{name}");
        n += 1;
    }
    eprintln!("fuzz corpus: {n} seeds replayed, crashes 0");
}
