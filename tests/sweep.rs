//! Sweeps give the same results whatever the thread count, and the same as each case alone.

use evtraction::scenario;
use evtraction::sweep::{SweepSpec, run};

const SPEC: &str = r#"
scenario = "test1"
[base.scenario]
t_end_s = 0.06
load_step_s = 0.04
window_pre_s = [0.03, 0.04]
window_post_s = [0.05, 0.06]
[base.control]
speed_source = "encoder"
[grid]
"control.controller" = ["dtc", "dtnc"]
"scenario.load_final_nm" = [18.0, 22.0]
"#;

#[test]
fn same_digests_with_one_and_two_threads_and_alone() {
    let spec = SweepSpec::from_toml(SPEC).unwrap();
    assert_eq!(spec.cases().len(), 4);
    let a = run(&spec, 1, &|_, _| {}).unwrap();
    let b = run(&spec, 2, &|_, _| {}).unwrap();
    let da: Vec<_> = a.iter().map(|r| r.trace_sha256.clone().unwrap()).collect();
    let db: Vec<_> = b.iter().map(|r| r.trace_sha256.clone().unwrap()).collect();
    assert_eq!(da, db);
    for (case, d) in spec.cases().iter().zip(&da) {
        assert_eq!(&scenario::run("test1", &spec.base, case).unwrap().digest, d);
    }
    // All four differ.
    let mut u = da.clone();
    u.sort();
    u.dedup();
    assert_eq!(u.len(), 4);
    assert!(evtraction::sweep::to_csv(&a).lines().count() == 5);
}

#[test]
fn bad_sweeps_are_named() {
    assert!(SweepSpec::from_toml("scenario = \"nope\"").unwrap_err().to_string().contains("scenario"));
    let e = SweepSpec::from_toml("scenario = \"test1\"\n[grid]\nx = 3\n").unwrap_err().to_string();
    assert!(e.contains("grid.x"), "{e}");
    let s = SweepSpec::from_toml("scenario = \"test1\"\n[base.motor]\nld_h = -1.0\n").unwrap();
    assert!(run(&s, 1, &|_, _| {}).unwrap_err().to_string().contains("motor.ld_h"));
}
