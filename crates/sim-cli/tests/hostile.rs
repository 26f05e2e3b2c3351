//! Hostile inputs against the built `sim-cli` (and, where a fault must be injected, the library):
//! absurd run sizes, outputs that must not lie (full disk, signals, concurrent runs, stale files),
//! I/O errors that name the file, NaN that must not escape, dishonest sweeps. Each table row is
//! one case; every test prints how many it ran.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim-cli"))
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile").join(name);
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(d.parent().unwrap()).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .map(|r| r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// No file that looks complete and no temporary file.
fn assert_no_outputs(dir: &Path, case: &str) {
    let left = names(dir);
    assert!(left.is_empty(), "{case}: left behind {left:?}");
}

/// A short Test 1 (10 ms, windows inside it).
const SHORT: [&str; 6] = [
    "--set",
    "scenario.t_end_s=0.01",
    "--set",
    "scenario.window_pre_s=[0.004,0.005]",
    "--set",
    "scenario.window_post_s=[0.008,0.01]",
];

/// One CLI case: arguments (`{dir}` is replaced by the case's scratch directory, `{out}` by an
/// output directory inside it), the words stderr must contain, and whether it must succeed.
struct Case {
    name: &'static str,
    args: Vec<String>,
    files: Vec<(&'static str, String)>,
    ok: bool,
    stderr_has: Vec<&'static str>,
}

fn case(name: &'static str, args: &[&str], ok: bool, stderr_has: &[&'static str]) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        files: vec![],
        ok,
        stderr_has: stderr_has.to_vec(),
    }
}

impl Case {
    fn with(mut self, file: &'static str, text: impl Into<String>) -> Self {
        self.files.push((file, text.into()));
        self
    }
}

/// Runs the cases; a refused case must leave no outputs and name what it says.
fn run_cases(group: &str, cases: Vec<Case>) -> usize {
    let n = cases.len();
    for c in cases {
        let dir = tmp(&format!("{group}-{}", c.name));
        fs::create_dir_all(&dir).unwrap();
        for (f, text) in &c.files {
            fs::write(dir.join(f), text).unwrap();
        }
        let out = dir.join("out");
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{out}", out.to_str().unwrap()).replace("{dir}", dir.to_str().unwrap()))
            .collect();
        let o = bin().args(&args).output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.success(), c.ok, "{group}/{}: {args:?}\n{e}", c.name);
        for w in &c.stderr_has {
            assert!(e.contains(w), "{group}/{}: stderr lacks {w:?}:\n{e}", c.name);
        }
        assert!(!e.contains("panicked"), "{group}/{}: {e}", c.name);
        if !c.ok {
            assert!(e.starts_with("error: ") || e.contains("\nerror: "), "{group}/{}: {e}", c.name);
            assert!(!out.join("metrics.json").exists(), "{group}/{}: metrics.json after a failure", c.name);
        }
    }
    eprintln!("hostile {group}: {n} cases");
    n
}

const HUGE_SWEEP: &str = "scenario = \"test1\"\n[grid]\n\"control.torque_band_nm\" = [0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0]\n\"control.flux_band_wb\" = [0.001,0.002,0.003,0.004,0.005,0.006,0.007,0.008,0.009,0.01]\n\"scenario.load_final_nm\" = [1,2,3,4,5,6,7,8,9,10]\n\"scenario.load_initial_nm\" = [1,2,3,4,5,6,7,8,9,10]\n\"control.n_sub\" = [1,2,3,4,5,6,7,8,9,10]\n\"control.speed_divider\" = [1,2,3,4,5,6,7,8,9,10]\n";

fn sweep_file(grid: &str) -> String {
    format!(
        "scenario = \"test1\"\n[base.scenario]\nt_end_s = 0.01\nload_step_s = 0.005\nwindow_pre_s = [0.004, 0.005]\nwindow_post_s = [0.008, 0.01]\n[base.control]\nspeed_source = \"encoder\"\n[grid]\n{grid}"
    )
}

#[test]
fn limits_on_work() {
    let t1 = |extra: &[&str]| -> Vec<String> {
        let mut v = vec!["test1".to_string(), "--out".into(), "{out}".into()];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let mk = |name, args: Vec<String>, ok, has: &[&'static str]| Case {
        name,
        args,
        files: vec![],
        ok,
        stderr_has: has.to_vec(),
    };
    let cases = vec![
        mk(
            "period-1e-9",
            t1(&["--set", "control.control_period_s=1e-9"]),
            false,
            &["1000000000 simulation steps", "--max-steps"],
        ),
        case(
            "open-loop-2e9",
            &[
                "open-loop",
                "--speed-mech",
                "100",
                "--vd",
                "0",
                "--vq",
                "10",
                "--t-end",
                "1e4",
                "--dt",
                "1e-3",
                "--out",
                "{out}",
            ],
            false,
            &["2000000200 simulation steps"],
        ),
        case(
            "sweep-1e6",
            &["sweep", "--config", "{dir}/s.toml", "--out", "{out}"],
            false,
            &["1000000 cases", "--max-cases"],
        )
        .with("s.toml", HUGE_SWEEP),
        mk(
            "trace-memory",
            t1(&["--set", "output.decimation=1", "--set", "scenario.t_end_s=1000"]),
            false,
            &["MiB", "output.decimation", "--max-trace-mb"],
        ),
        mk("max-steps-flag", t1(&["--max-steps", "10"]), false, &["50000 simulation steps", "limit of 10"]),
        case(
            "limits-section",
            &["test1", "--config", "{dir}/c.toml", "--out", "{out}"],
            false,
            &["limit of 10"],
        )
        .with("c.toml", "[limits]\nmax_steps = 10\n"),
        mk("limits-set", t1(&["--set", "limits.max_steps=10"]), false, &["limit of 10"]),
        mk("limits-unknown-field", t1(&["--set", "limits.bogus=1"]), false, &["bogus"]),
        mk("limits-negative", t1(&["--set", "limits.max_steps=-1"]), false, &["limits"]),
        mk("max-trace-mb-0", t1(&["--max-trace-mb", "0"]), false, &["limit of 0 MiB"]),
        mk("raised-limit-allows", t1(&[&SHORT[..], &["--max-steps", "500"]].concat()), true, &[]),
        case(
            "sweep-max-cases-flag",
            &["sweep", "--config", "{dir}/s.toml", "--max-cases", "1", "--out", "{out}"],
            false,
            &["2 cases"],
        )
        .with("s.toml", sweep_file("\"control.controller\" = [\"dtc\", \"dtnc\"]\n")),
        case(
            "sweep-limits-section",
            &["sweep", "--config", "{dir}/s.toml", "--out", "{out}"],
            false,
            &["limit of 1"],
        )
        .with(
            "s.toml",
            sweep_file("\"control.controller\" = [\"dtc\", \"dtnc\"]\n") + "[limits]\nmax_cases = 1\n",
        ),
        case(
            "sweep-threads-capped",
            &["sweep", "--config", "{dir}/s.toml", "--threads", "100000", "--out", "{out}"],
            true,
            &["warning: --threads 100000 capped"],
        )
        .with("s.toml", sweep_file("\"control.controller\" = [\"dtc\"]\n")),
        case(
            "sweep-case-over-limit",
            &["sweep", "--config", "{dir}/s.toml", "--out", "{out}"],
            false,
            &["case 1", "simulation steps"],
        )
        .with("s.toml", sweep_file("\"control.control_period_s\" = [2e-5, 1e-10]\n")),
    ];
    run_cases("limits", cases);
}

#[test]
fn the_shipped_long_runs_are_within_the_default_limits() {
    use evtraction::limits::{Limits, check};
    let l = Limits::default();
    check("test2", "[scenario]\nt_end_s = 200.0\n", &[], &l).unwrap();
    check("test2", "[scenario]\nvariant = \"hs\"\n", &[], &l).unwrap();
    check("test1", "", &[], &l).unwrap();
    check("open-loop", "", &[], &l).unwrap();
    eprintln!("hostile limits-library: 4 cases");
}

#[test]
fn errors_name_the_file_and_the_action() {
    let blocked = |cmd: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = cmd.iter().map(|s| s.to_string()).collect();
        v.extend(["--out".to_string(), "{dir}/afile/out".to_string()]);
        v
    };
    let mk = |name, args: Vec<String>, has: &[&'static str]| Case {
        name,
        args,
        files: vec![("afile", String::new())],
        ok: false,
        stderr_has: has.to_vec(),
    };
    let cases = vec![
        case(
            "missing-config",
            &["test1", "--config", "{dir}/nope.toml"],
            false,
            &["cannot read config", "nope.toml: not found"],
        ),
        case("config-is-a-dir", &["test1", "--config", "{dir}"], false, &["cannot read config"]),
        case(
            "config-not-utf8",
            &["test1", "--config", "{dir}/c.toml"],
            false,
            &["cannot read config", "c.toml"],
        )
        .with("c.toml", unsafe { String::from_utf8_unchecked(vec![b'[', 0xff, 0xfe, b']']) }),
        case(
            "missing-sweep",
            &["sweep", "--config", "{dir}/nope.toml"],
            false,
            &["cannot read sweep file", "nope.toml: not found"],
        ),
        case(
            "missing-model",
            &["test1", "--model", "{dir}/w.json", "--out", "{out}"],
            false,
            &["cannot read weights document", "w.json: not found"],
        ),
        mk("test1-out-under-a-file", blocked(&["test1"]), &["cannot create output directory", "afile/out"]),
        mk("test2-out-under-a-file", blocked(&["test2"]), &["cannot create output directory", "afile/out"]),
        mk(
            "open-loop-out-under-a-file",
            blocked(&[
                "open-loop",
                "--speed-mech",
                "1",
                "--vd",
                "0",
                "--vq",
                "1",
                "--t-end",
                "1e-3",
                "--dt",
                "1e-4",
            ]),
            &["cannot create output directory"],
        ),
        mk("robustness-out-under-a-file", blocked(&["robustness"]), &["cannot create output directory"]),
        mk("compare-out-under-a-file", blocked(&["compare-dtc"]), &["cannot create output directory"]),
        case(
            "train-out-under-a-file",
            &["train-dtnc", "--epochs", "1", "--out", "{dir}/afile/w.json"],
            false,
            &["cannot create output directory", "afile"],
        )
        .with("afile", ""),
        case(
            "sweep-out-under-a-file",
            &["sweep", "--config", "{dir}/s.toml", "--out", "{dir}/afile/out"],
            false,
            &["cannot create output directory"],
        )
        .with("afile", "")
        .with("s.toml", sweep_file("\"control.controller\" = [\"dtc\"]\n")),
    ];
    // Each of these would run for seconds (robustness: minutes) if --out were checked after the
    // simulation; checked first, they fail at once.
    let t0 = Instant::now();
    run_cases("errors", cases);
    assert!(t0.elapsed() < Duration::from_secs(60), "{:?}", t0.elapsed());
}

#[test]
fn no_nan_escapes() {
    let ol = |speed: &str, vd: &str, vq: &str, t_end: &str| -> Vec<String> {
        [
            "open-loop",
            "--speed-mech",
            speed,
            "--vd",
            vd,
            "--vq",
            vq,
            "--t-end",
            t_end,
            "--dt",
            "1e-4",
            "--out",
            "{out}",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let mk = |name, args: Vec<String>, ok, has: &[&'static str]| Case {
        name,
        args,
        files: vec![],
        ok,
        stderr_has: has.to_vec(),
    };
    let cases = vec![
        mk("open-loop-speed-1e300", ol("1e300", "0", "0", "1e-3"), false, &["speed_mech_rad_s"]),
        mk("open-loop-speed-nan", ol("NaN", "0", "0", "1e-3"), false, &["speed_mech_rad_s"]),
        mk("open-loop-vd-1e300", ol("100", "1e300", "0", "1e-3"), false, &["vd_v"]),
        mk("open-loop-vq-inf", ol("100", "0", "inf", "1e-3"), false, &["vq_v"]),
        mk("open-loop-t-end-inf", ol("100", "0", "0", "inf"), false, &["t_end_s"]),
        mk("open-loop-diverges", ol("0", "0", "9000", "1e-1"), false, &["diverged", "stator current"]),
        mk(
            "open-loop-dt-0",
            ["open-loop", "--speed-mech", "1", "--vd", "0", "--vq", "1", "--t-end", "1", "--dt", "0"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            false,
            &["dt_s"],
        ),
        mk(
            "test1-nan-set",
            ["test1", "--set", "scenario.speed_ref_rad_s=nan", "--out", "{out}"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            false,
            &["scenario.speed_ref_rad_s"],
        ),
        mk(
            "test1-inf-load",
            ["test1", "--set", "scenario.load_final_nm=inf", "--out", "{out}"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            false,
            &["scenario.load_final_nm"],
        ),
        mk(
            "test2-window-nan",
            ["test2", "--set", "scenario.straight_window_s=[nan, 1.0]", "--out", "{out}"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            false,
            &["scenario.straight_window_s"],
        ),
    ];
    run_cases("nan", cases);
}

fn metrics_of(out: &Path) -> serde_json::Value {
    let text = fs::read_to_string(out.join("metrics.json")).unwrap();
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    serde_json::from_str(&text).unwrap()
}

/// Shortened runs: Test 1 at 0.5 s just works (windows follow t_end); Test 1 ending before its
/// load step reports its settling metrics null with `settled: false`; Test 2 at 0.5 s reports
/// the windows it never reached as null, not as zero errors.
#[test]
fn shortened_runs_report_null_not_numbers_they_did_not_measure() {
    let run = |name: &str, args: &[&str]| -> serde_json::Value {
        let out = tmp(name);
        let o = bin().args(args).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        metrics_of(&out)
    };
    let m = run("t1-half", &["test1", "--set", "scenario.t_end_s=0.5"]);
    assert_eq!(m["windows"]["post"]["t1_s"], 0.5);
    assert!(m["windows"]["post"]["speed_mean_rad_s"].as_f64().unwrap() > 300.0);
    let m = run("t1-before-step", &["test1", "--set", "scenario.t_end_s=0.05"]);
    assert_eq!(m["speed"]["settled"], false);
    assert!(m["speed"]["settling_time_2pct_s"].is_null() && m["speed"]["load_step_dip_rad_s"].is_null());
    let m = run("t2-half", &["test2", "--set", "scenario.t_end_s=0.5"]);
    assert!(m["straight"].is_null(), "{}", m["straight"]);
    assert!(m["turns"][0].is_null() && m["turns"][1].is_null());
    assert!(m["launch"]["t_99pct_s"].is_null() && m["launch"]["ax_mean_mps2"].is_null());
    assert!(m["launch"]["static_fz_n"][0].as_f64().unwrap() > 4000.0);
    let m = run(
        "t2-windows-inside",
        &["test2", "--set", "scenario.t_end_s=0.5", "--set", "scenario.straight_window_s=[0.3,0.5]"],
    );
    assert!(m["straight"]["speed_mean_mps"].as_f64().unwrap() > 0.0);
    eprintln!("hostile shortened: 4 cases");
}

#[test]
fn sweep_honesty() {
    let sw = |grid: &str| sweep_file(grid);
    let args = &["sweep", "--config", "{dir}/s.toml", "--out", "{out}"];
    let cases = vec![
        case("unknown-key", args, false, &["grid.control.bogus"])
            .with("s.toml", sw("\"control.bogus\" = [1]\n")),
        case("wrong-type", args, false, &["control.torque_band_nm"])
            .with("s.toml", sw("\"control.torque_band_nm\" = [\"x\"]\n")),
        case("invalid-value", args, false, &["control.torque_band_nm", "case 1"])
            .with("s.toml", sw("\"control.torque_band_nm\" = [0.5, -1.0]\n")),
        case("invalid-combination", args, false, &["scenario.window_post_s"])
            .with("s.toml", sw("\"scenario.t_end_s\" = [0.01, 0.005]\n")),
        case("nan-value", args, false, &["control.flux_band_wb"])
            .with("s.toml", sw("\"control.flux_band_wb\" = [nan]\n")),
        case("unknown-top-key", args, false, &["unknown sweep key"])
            .with("s.toml", "bogus = 1\n".to_string() + &sw("")),
        case("empty-axis", args, false, &["non-empty array"]).with("s.toml", sw("\"control.n_sub\" = []\n")),
        case("not-an-array", args, false, &["non-empty array"]).with("s.toml", sw("\"control.n_sub\" = 4\n")),
        case("unknown-scenario", args, false, &["unknown scenario"]).with("s.toml", "scenario = \"nope\"\n"),
        case("bad-base", args, false, &["base"])
            .with("s.toml", "scenario = \"test1\"\n[base.motor]\nbogus = 1\n"),
        case("limits-max-cases-0", args, false, &["limit of 0"])
            .with("s.toml", sw("\"control.n_sub\" = [4]\n") + "[limits]\nmax_cases = 0\n"),
    ];
    let n = run_cases("sweep", cases);
    // Refused sweeps run no case and write nothing.
    for c in ["unknown-key", "invalid-value", "invalid-combination"] {
        assert_no_outputs(&tmp_existing(&format!("sweep-{c}")).join("out"), c);
    }
    eprintln!("hostile sweep: {n} refused before any case");
}

fn tmp_existing(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile").join(name)
}

/// A case that fails at run time (a load that runs the speed away) makes the sweep exit 1 with
/// the results written; `--keep-going` exits 0. Strings in sweep.csv are quoted once; no
/// progress bar without a terminal.
#[test]
fn a_failed_case_fails_the_sweep_unless_keep_going() {
    let dir = tmp("sweep-failing");
    fs::create_dir_all(&dir).unwrap();
    let spec = sweep_file("\"control.controller\" = [\"dtc\"]\n\"scenario.load_final_nm\" = [20.0, -1e9]\n");
    fs::write(dir.join("s.toml"), spec).unwrap();
    let run = |keep: bool| {
        let out = dir.join(if keep { "keep" } else { "strict" });
        let mut c = bin();
        c.args(["sweep", "--config"]).arg(dir.join("s.toml")).arg("--out").arg(&out);
        if keep {
            c.arg("--keep-going");
        }
        (c.output().unwrap(), out)
    };
    let (o, out) = run(false);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("1 of 2 sweep cases failed") && e.contains("--keep-going"), "{e}");
    assert!(!e.contains('\r') && !e.contains("[#"), "progress bar drawn without a terminal: {e:?}");
    let csv = fs::read_to_string(out.join("sweep.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[1], "dtc", "{csv}");
    assert!(!csv.contains("\"\"dtc\"\""), "{csv}");
    assert!(csv.lines().nth(2).unwrap().contains("diverged"), "{csv}");
    let (o, _) = run(true);
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!("hostile sweep-failing: 2 cases");
}

/// A complete run leaves its files, `run.json` (status, digest, version, files) and
/// `metrics.json`, nothing else; the next run into the same directory removes what only the
/// previous run's marker lists, nothing else (not a path outside the directory).
#[test]
fn outputs_cannot_lie() {
    let out = tmp("complete");
    let o = bin().arg("test1").args(SHORT).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8_lossy(&o.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("trace_sha256 ").map(str::to_string))
        .unwrap();
    assert_eq!(names(&out), ["config.toml", "metrics.json", "run.json", "trace.csv", "trace.mcap"]);
    let marker: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(marker["status"], "complete");
    assert_eq!(marker["digest"], printed.as_str());
    assert_eq!(marker["engine_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        marker["files"],
        serde_json::json!(["config.toml", "trace.csv", "trace.mcap", "metrics.json"])
    );
    assert_eq!(metrics_of(&out)["trace_sha256"], printed.as_str());

    // Stale files: listed by the previous marker → removed; unlisted or outside → kept.
    let outside = out.parent().unwrap().join("complete-outside.txt");
    fs::write(&outside, "keep").unwrap();
    fs::write(out.join("old.csv"), "stale").unwrap();
    fs::write(out.join("mine.txt"), "keep").unwrap();
    fs::write(out.join(".hidden"), "keep").unwrap();
    let mut m = marker.clone();
    m["files"] =
        serde_json::json!(["old.csv", "../complete-outside.txt", "/etc/hostname", ".hidden", "metrics.json"]);
    fs::write(out.join("run.json"), m.to_string()).unwrap();
    let o = bin()
        .arg("open-loop")
        .args(["--speed-mech", "100", "--vd", "0", "--vq", "20", "--t-end", "1e-3", "--dt", "1e-4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&out),
        [".hidden", "config.toml", "mine.txt", "open_loop.csv", "run.json", "trace.csv", "trace.mcap"]
    );
    assert!(outside.exists(), "a path outside the directory was removed");
    let marker: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(marker["scenario"], "open-loop");
    eprintln!("hostile outputs: 2 cases");
}

/// Two runs into one directory at once: the directory ends with one run's complete, consistent
/// set (marker digest = metrics digest; the CSV has that run's row count), no temporary file.
#[test]
fn concurrent_runs_do_not_interleave() {
    let out = tmp("concurrent");
    for round in 0..3 {
        let spawn = |t_end: &str| {
            bin()
                .arg("test1")
                .args([
                    "--set",
                    &format!("scenario.t_end_s={t_end}"),
                    "--set",
                    "output.decimation=1",
                    "--out",
                ])
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn("0.02"), spawn("0.03"));
        for c in [a, b] {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "round {round}: {}", stderr(&o));
        }
        let m = metrics_of(&out);
        let marker: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(marker["digest"], m["trace_sha256"], "round {round}");
        let rows = fs::read_to_string(out.join("trace.csv")).unwrap().lines().count() - 1;
        let want = if m["t_end_s"] == 0.02 { 1000 } else { 1500 };
        assert_eq!(rows, want, "round {round}: {}", m["t_end_s"]);
        let config = fs::read_to_string(out.join("config.toml")).unwrap();
        assert!(config.contains(&format!("t_end_s = {}", m["t_end_s"])), "round {round}");
        assert!(names(&out).iter().all(|n| !n.ends_with(".tmp")), "{:?}", names(&out));
    }
    eprintln!("hostile concurrent: 3 cases");
}

/// Waits until a temporary file of `name` appears in `dir` (the run is writing), up to `limit`.
fn wait_for_temp(dir: &Path, name: &str, limit: Duration) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if names(dir).iter().any(|n| n.starts_with(&format!(".{name}.")) && n.ends_with(".tmp")) {
            return true;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    false
}

#[cfg(unix)]
fn signal(pid: u32, sig: &str) {
    let ok = Command::new("kill").args([&format!("-{sig}"), &pid.to_string()]).status().unwrap().success();
    assert!(ok, "kill -{sig} {pid}");
}

/// SIGINT (and SIGTERM) while the outputs are being written: exit 130, no metrics.json, no
/// run.json, no temporary file; the same signal during the simulation ends the run at once with
/// nothing written.
#[cfg(unix)]
#[test]
fn a_signal_during_writing_leaves_no_metrics() {
    let mut caught = 0;
    for (round, sig) in ["INT", "TERM", "INT"].iter().enumerate() {
        let out = tmp(&format!("signal-{round}"));
        fs::create_dir_all(&out).unwrap();
        // 1 s at every control step: a 50 001-row trace, long enough to catch while writing.
        let mut child = bin()
            .args(["test1", "--set", "output.decimation=1", "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let writing = wait_for_temp(&out, "trace.csv", Duration::from_secs(120));
        assert!(writing, "the run never wrote trace.csv");
        signal(child.id(), sig);
        let status = child.wait().unwrap();
        let mut e = String::new();
        std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut e).unwrap();
        if status.success() {
            // The signal came after the last rename: then the run is complete and consistent.
            assert!(out.join("metrics.json").exists() && out.join("run.json").exists());
            continue;
        }
        caught += 1;
        assert_eq!(status.code(), Some(130), "{e}");
        assert!(e.contains("interrupted while writing") && e.contains("no metrics.json"), "{e}");
        assert_no_outputs(&out, &format!("SIG{sig}"));
    }
    assert!(caught >= 2, "only {caught} of 3 signals arrived during writing");
    // During the simulation: ends at once, nothing written.
    let out = tmp("signal-sim");
    let mut child = bin()
        .args(["test1", "--set", "scenario.t_end_s=20", "--out"])
        .arg(&out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    signal(child.id(), "INT");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert_no_outputs(&out, "SIGINT during the simulation");
    eprintln!("hostile signals: 4 cases ({caught} caught while writing)");
}

/// A full disk: a 64 KiB tmpfs where the test can mount one (root), and always a simulated
/// ENOSPC through the writer seam. Either way: an error naming the file, no metrics.json, no
/// run.json, no temporary file.
#[test]
fn a_full_disk_leaves_no_metrics() {
    // The writer seam (every platform, every user).
    let out = tmp("enospc-seam");
    let run = evtraction::scenario::run(
        "test1",
        "[scenario]\nt_end_s = 0.01\nwindow_pre_s = [0.004, 0.005]\nwindow_post_s = [0.008, 0.01]\n",
        &[],
    )
    .unwrap();
    for budget in [0, 100, 1_000, 5_000] {
        let mut t = evtraction::atomic::Transaction::begin(&out).unwrap();
        t.inject_write_fault(budget);
        let e = evtraction::output::write_run_in(t, &run, "evtraction.test1.").unwrap_err().to_string();
        assert!(e.contains("No space left on device") && e.starts_with("cannot write"), "{budget}: {e}");
        assert_no_outputs(&out, &format!("seam {budget}"));
    }
    let mut cases = 4;
    // A real full file system.
    #[cfg(target_os = "linux")]
    {
        let mnt = tmp("enospc-tmpfs");
        fs::create_dir_all(&mnt).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
            .arg(&mnt)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if mounted {
            let o = bin().arg("test1").args(SHORT).arg("--out").arg(&mnt).output().unwrap();
            let e = stderr(&o);
            let listing = names(&mnt);
            let _ = Command::new("umount").arg(&mnt).status();
            assert!(!o.status.success(), "{e}");
            assert!(e.contains("No space left on device") && e.contains(mnt.to_str().unwrap()), "{e}");
            assert!(listing.is_empty(), "{listing:?}");
            cases += 1;
        } else {
            eprintln!("hostile full-disk: no tmpfs mount here (not root?); the writer seam covers it");
        }
    }
    eprintln!("hostile full-disk: {cases} cases");
}

/// A read-only file system for --out (where a read-only tmpfs can be mounted): refused before
/// the simulation, naming the directory.
#[cfg(target_os = "linux")]
#[test]
fn a_read_only_out_is_refused_before_the_run() {
    let mnt = tmp("ro-tmpfs");
    fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "ro,size=64k", "tmpfs"])
        .arg(&mnt)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("hostile read-only: no tmpfs mount here; skipped");
        return;
    }
    let t0 = Instant::now();
    let o = bin().args(["test1", "--out"]).arg(&mnt).output().unwrap();
    let _ = Command::new("umount").arg(&mnt).status();
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("cannot write into output directory") && e.contains("Read-only file system"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(5), "refused only after {:?}", t0.elapsed());
    eprintln!("hostile read-only: 1 case");
}

/// MCAP and CSV never turn a non-finite value into a number.
#[test]
fn writers_keep_non_finite_values_non_finite() {
    use evtraction::trace::{Trace, sig};
    let mut trace = Trace::new(vec![sig("t_s", "s", "/x"), sig("v_m", "m", "/x")], 1);
    trace.record(0, &[0.0, f64::NAN]);
    trace.record(1_000, &[1e-6, f64::INFINITY]);
    trace.record(2_000, &[2e-6, 1.5]);
    let run = evtraction::scenario::RunOutput {
        scenario: "test1".into(),
        metrics: serde_json::json!({}),
        metrics_json: "{}\n".into(),
        summary: String::new(),
        digest: trace.digest(),
        trace,
        config: String::new(),
    };
    let dir = tmp("nonfinite");
    fs::create_dir_all(&dir).unwrap();
    evtraction::output::write_mcap(&dir.join("t.mcap"), &run, "x.").unwrap();
    let bytes = fs::read(dir.join("t.mcap")).unwrap();
    let vals: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| serde_json::from_slice::<serde_json::Value>(&m.unwrap().data).unwrap()["v_m"].clone())
        .collect();
    assert_eq!(vals, [serde_json::Value::Null, serde_json::Value::Null, serde_json::json!(1.5)]);
    evtraction::output::write_csv(&dir.join("t.csv"), &run.trace).unwrap();
    let csv = fs::read_to_string(dir.join("t.csv")).unwrap();
    assert!(csv.contains("NaN") && csv.contains("inf"), "{csv}");
    eprintln!("hostile non-finite: 2 cases");
}

#[test]
fn config_and_override_abuse() {
    let t1 = |extra: &[&str]| -> Vec<String> {
        let mut v = vec!["test1".to_string(), "--print-config".into()];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let mk = |name, args: Vec<String>, ok, has: &[&'static str]| Case {
        name,
        args,
        files: vec![],
        ok,
        stderr_has: has.to_vec(),
    };
    let deep = format!("x = {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    let cases = vec![
        mk("set-no-equals", t1(&["--set", "control.n_sub"]), false, &["KEY=VALUE"]),
        mk("set-empty-key", t1(&["--set", "=1"]), false, &["empty key"]),
        mk("set-double-dot", t1(&["--set", "control..n_sub=1"]), false, &["control"]),
        mk("set-u32-overflow", t1(&["--set", "control.n_sub=4294967296"]), false, &["control.n_sub"]),
        mk("set-section-as-value", t1(&["--set", "control=1"]), false, &["control"]),
        mk("set-under-a-value", t1(&["--set", "control.n_sub.x=1"]), false, &["control.n_sub"]),
        mk("set-unknown-preset", t1(&["--set", "motor.preset=nope"]), false, &["motor.preset"]),
        mk("set-wrong-enum", t1(&["--set", "control.controller=pid"]), false, &["controller"]),
        case(
            "deep-nesting",
            &["test1", "--config", "{dir}/c.toml", "--print-config"],
            false,
            &["config parse error"],
        )
        .with("c.toml", deep),
        case(
            "binary-garbage",
            &["test1", "--config", "{dir}/c.toml", "--print-config"],
            false,
            &["config parse error"],
        )
        .with("c.toml", "\u{1}\u{2}[[[=\u{7f}"),
        case(
            "duplicate-key",
            &["test1", "--config", "{dir}/c.toml", "--print-config"],
            false,
            &["duplicate"],
        )
        .with("c.toml", "[control]\nn_sub = 4\nn_sub = 5\n"),
        case("tampered-model", &["test1", "--model", "{dir}/w.json", "--out", "{out}"], false, &["dtnc"])
            .with("w.json", evtraction::models::RAW_JSON.replacen("-2.0029", "-2.0028", 1)),
        case("model-not-json", &["test1", "--model", "{dir}/w.json", "--out", "{out}"], false, &["dtnc"])
            .with("w.json", "not json"),
        mk(
            "dtnc-on-test2",
            vec![
                "test2".into(),
                "--out".into(),
                "{out}".into(),
                "--set".into(),
                "control.controller=dtnc".into(),
            ],
            false,
            &["control.controller"],
        ),
    ];
    run_cases("config", cases);
}
