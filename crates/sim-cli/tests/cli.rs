//! The command-line contract: outputs, metric keys, exit codes, messages.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sim-cli"))
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort();
    k
}

#[test]
fn test1_writes_metrics_trace_and_mcap() {
    let out = tmp("t1");
    let o = bin()
        .args(["test1", "--set", "scenario.t_end_s=0.1", "--set", "scenario.window_pre_s=[0.05,0.06]"])
        .args(["--set", "scenario.window_post_s=[0.08,0.1]", "--set", "scenario.load_step_s=0.07", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(
        keys(&m),
        [
            "control_period_s",
            "controller",
            "observer",
            "scenario",
            "speed",
            "speed_source",
            "t_end_s",
            "trace_sha256",
            "windows"
        ]
    );
    assert!(stdout.contains(m["trace_sha256"].as_str().unwrap()));
    // The load step at 0.07 s comes before the ramp to 400 rad/s ends (0.2 s): never settled.
    assert_eq!(m["speed"]["settled"], false);
    assert!(m["speed"]["settling_time_2pct_s"].is_null());
    assert_eq!(
        keys(&m["speed"]),
        [
            "load_step_dip_rad_s",
            "load_step_recovery_s",
            "overshoot_pct",
            "settled",
            "settling_after_ramp_s",
            "settling_time_0p5pct_s",
            "settling_time_2pct_s"
        ]
    );
    for w in ["pre", "post"] {
        assert_eq!(
            keys(&m["windows"][w]),
            [
                "flux_mean_wb",
                "flux_ripple_pp_pct",
                "flux_ripple_std_pct",
                "phase_current_rms_a",
                "speed_error_mean_rad_s",
                "speed_mean_rad_s",
                "switching_frequency_hz",
                "t0_s",
                "t1_s",
                "torque_mean_nm",
                "torque_ripple_pp_pct",
                "torque_ripple_std_pct"
            ]
        );
    }
    // CSV: header with unit-suffixed names, 5000 steps / decimation 10 = 500 rows.
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("t_s,speed_mech_rad_s,"));
    assert_eq!(lines.count(), 500);
    // MCAP: readable, JSON schema per channel, ns log times.
    let bytes = std::fs::read(out.join("trace.mcap")).unwrap();
    let mut topics = std::collections::BTreeMap::new();
    let mut last_t = 0;
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let schema = msg.channel.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(msg.channel.message_encoding, "json");
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        assert!(v["t_s"].is_number());
        last_t = last_t.max(msg.log_time);
        *topics.entry(msg.channel.topic.clone()).or_insert(0) += 1;
    }
    assert_eq!(topics.keys().collect::<Vec<_>>(), ["/control", "/inverter", "/motor", "/observer"]);
    assert!(topics.values().all(|n| *n == 500));
    assert_eq!(last_t, 499 * 10 * 20_000);
}

#[test]
fn bad_input_exits_non_zero_naming_the_field() {
    for (args, field) in [
        (vec!["--set", "motor.ld_h=-1e-3"], "motor.ld_h"),
        (vec!["--set", "control.control_period_s=2e-3"], "control.control_period_s"),
        (vec!["--set", "inverter.v_dc_v=nan"], "inverter.v_dc_v"),
        (vec!["--set", "motor.nonsense=1.0"], "nonsense"),
    ] {
        let o = bin().arg("test1").args(&args).arg("--out").arg(tmp("bad")).output().unwrap();
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(field), "{args:?}: {e}");
    }
    let p = tmp("cfg");
    std::fs::create_dir_all(&p).unwrap();
    std::fs::write(p.join("bad.toml"), "[scenario]\nt_end_s = -1.0\n").unwrap();
    let o = bin().arg("test1").arg("--config").arg(p.join("bad.toml")).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("scenario.t_end_s"));
}

#[test]
fn print_config_round_trips() {
    let o = bin().args(["test1", "--print-config"]).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("rs_ohm = 0.45") && text.contains("[control.smc]"), "{text}");
    let p = tmp("pc");
    std::fs::create_dir_all(&p).unwrap();
    std::fs::write(p.join("c.toml"), &text).unwrap();
    let o = bin().arg("test1").arg("--config").arg(p.join("c.toml")).arg("--print-config").output().unwrap();
    assert_eq!(String::from_utf8(o.stdout).unwrap(), text);
}

#[test]
fn open_loop_writes_the_documented_csv() {
    let out = tmp("ol");
    let o = bin()
        .args([
            "open-loop",
            "--speed-mech",
            "200",
            "--vd",
            "-20",
            "--vq",
            "80",
            "--t-end",
            "5e-3",
            "--dt",
            "5e-5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("open_loop.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t_s,id_a,iq_a,torque_nm");
    assert_eq!(lines.count(), 101);
    let o = bin()
        .args(["open-loop", "--speed-mech", "200", "--vd", "0", "--vq", "0", "--t-end", "-1", "--dt", "1e-5"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("t_end_s"));
}

/// Test 2's schema: instanced columns `motor/N.<field>` in the CSV, and on MCAP the same field set
/// for every motor (one Foxglove layout serves `/motor/1` … `/motor/4`), `t_s` in every channel.
#[test]
fn test2_topics_share_one_field_set_per_instance() {
    let out = tmp("t2");
    let o = bin().args(["test2", "--set", "scenario.t_end_s=0.01", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header[..3], ["t_s", "steer_rad", "x_m"]);
    for name in ["yaw_rate_rad_s", "motor/1.speed_mech_rad_s", "motor/4.psi_beta_wb", "inverter/b.master"] {
        assert!(header.contains(&name), "{name} not in {header:?}");
    }
    let bytes = std::fs::read(out.join("trace.mcap")).unwrap();
    let mut fields = std::collections::BTreeMap::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        assert!(v["t_s"].is_number());
        fields.entry(msg.channel.topic.clone()).or_insert_with(|| keys(&v));
    }
    assert_eq!(
        fields.keys().collect::<Vec<_>>(),
        ["/inverter/a", "/inverter/b", "/motor/1", "/motor/2", "/motor/3", "/motor/4", "/vehicle"]
    );
    for t in ["/motor/2", "/motor/3", "/motor/4"] {
        assert_eq!(fields[t], fields["/motor/1"], "{t}");
    }
    assert_eq!(fields["/inverter/b"], fields["/inverter/a"]);
    assert!(fields["/motor/1"].contains(&"i_alpha_a".to_string()));
    assert_eq!(fields["/motor/1"].len(), 20);
}

/// The digest line `sim-cli` prints.
fn printed_digest(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = stdout.lines().find_map(|l| l.strip_prefix("trace_sha256 ")).expect("digest line");
    line.trim().to_string()
}

/// A run records itself: `--out` holds `config.toml`, and `--config DIR/config.toml` reproduces
/// the digest (Test 1 shortened to 0.1 s with the metric windows left to follow the timeline, and
/// Test 2 shortened to 10 ms); the MCAP is LZ4-chunked with a chunk index, and its Metadata record
/// `evtraction` carries the config, the engine version, the git commit and the digest.
#[test]
fn a_run_reproduces_from_its_own_config_and_records_it_in_the_mcap() {
    for (scenario, t_end) in [("test1", "0.1"), ("test2", "0.01")] {
        let first = tmp(&format!("{scenario}-first"));
        let o = bin()
            .args([scenario, "--set", &format!("scenario.t_end_s={t_end}"), "--out"])
            .arg(&first)
            .output();
        let digest = printed_digest(&o.unwrap());
        let config = std::fs::read_to_string(first.join("config.toml")).unwrap();
        assert!(config.contains(&format!("t_end_s = {t_end}")), "{config}");
        let again = tmp(&format!("{scenario}-again"));
        let o = bin()
            .arg(scenario)
            .arg("--config")
            .arg(first.join("config.toml"))
            .arg("--out")
            .arg(&again)
            .output();
        assert_eq!(printed_digest(&o.unwrap()), digest, "{scenario}");
        assert_eq!(std::fs::read_to_string(again.join("config.toml")).unwrap(), config);

        let bytes = std::fs::read(first.join("trace.mcap")).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("summary section");
        assert!(!summary.chunk_indexes.is_empty());
        assert!(summary.chunk_indexes.iter().all(|c| c.compression == "lz4"), "{scenario}");
        assert_eq!(summary.metadata_indexes.len(), 1);
        let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
        assert_eq!(meta.name, "evtraction");
        let m = &meta.metadata;
        assert_eq!(m["scenario"], scenario);
        assert_eq!(m["config"], config);
        assert_eq!(m["trace_sha256"], digest);
        assert_eq!(m["engine_version"], env!("CARGO_PKG_VERSION"));
        let commit = &m["git_commit"];
        assert!(commit == "unknown" || commit.len() == 40, "{commit}");
        for schema in summary.schemas.values() {
            let s: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
            assert_eq!(keys(&s["properties"]), {
                let mut r: Vec<String> =
                    s["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().into()).collect();
                r.sort();
                r
            });
        }
    }
}

#[test]
fn test1_fw_runs_above_base_speed_and_reproduces_from_its_config() {
    // A short field-weakening ramp: the torque limit from the start (3000 rad/s²) to 700 rad/s.
    let out = tmp("t1fw");
    let o = bin()
        .args(["test1-fw", "--set", "scenario.t_end_s=0.5", "--set", "scenario.load_step_s=0.4"])
        .args(["--set", "scenario.profile.accel_rad_s2=3000.0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("field weakening") && stdout.contains("on the torque limit"), "{stdout}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["scenario"], "test1-fw");
    let fw = &m["field_weakening"];
    assert_eq!(
        keys(fw),
        [
            "base_speed_mech_rad_s",
            "corner_flux_wb",
            "max_speed_mech_rad_s",
            "post",
            "pre",
            "speed_max_rad_s",
            "torque_limited",
            "voltage_margin"
        ]
    );
    // Post window [0.467, 0.5) s after the 10 N·m step at 0.4 s: 700 rad/s held, flux at ψ_max.
    let speed = m["windows"]["post"]["speed_mean_rad_s"].as_f64().unwrap();
    assert!((speed - 700.0).abs() < 3.5, "{speed}");
    let ratio = fw["post"]["flux_to_limit_mean"].as_f64().unwrap();
    assert!((ratio - 1.0).abs() < 0.02, "{ratio}");
    assert!(fw["torque_limited"]["time_s"].as_f64().unwrap() > 0.1);
    assert!(stdout.contains(m["trace_sha256"].as_str().unwrap()));
    assert!(out.join("trace.mcap").exists() && out.join("trace.csv").exists());
    // Its config.toml reproduces the digest under plain `test1`.
    let o = bin()
        .arg("test1")
        .arg("--config")
        .arg(out.join("config.toml"))
        .arg("--out")
        .arg(tmp("t1fw2"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(printed_digest(&o), m["trace_sha256"].as_str().unwrap());
}
