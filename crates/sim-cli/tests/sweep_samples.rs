//! `sim-cli sweep` runs the `[samples]` table: the rows (draws and digests) are those of the
//! library's `samples::SweepFile`, whatever the thread count.

use evtraction::samples::{SweepFile, run_cases};
use std::path::PathBuf;
use std::process::Command;

const FILE: &str = r#"
scenario = "open-loop"
[base]
t_end_s = 0.002
[grid]
"speed_mech_rad_s" = [100.0, 200.0]
[samples]
n = 3
seed = 5
[samples.fields]
"vd_v" = { dist = "uniform", low = -20.0, high = 20.0 }
"motor.rs_ohm" = { dist = "tolerance", rel = 0.05 }
"#;

#[test]
fn sweep_with_samples_matches_the_library() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sweep_samples");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("s.toml");
    std::fs::write(&f, FILE).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_sim-cli"))
        .args(["sweep", "--threads", "2", "--config"])
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("out/sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 2 * 3);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header[..5], ["case", "motor.rs_ohm", "speed_mech_rad_s", "vd_v", "trace_sha256"]);

    let file = SweepFile::from_toml(FILE).unwrap();
    let cases = file.cases().unwrap();
    let rows = run_cases(&file.spec.scenario, &file.spec.base, &cases, 1, &|_, _| {}).unwrap();
    for (line, (row, case)) in lines[1..].iter().zip(rows.iter().zip(&cases)) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[0], row.case.to_string());
        assert_eq!(cells[4], row.trace_sha256.as_deref().unwrap());
        let vd = case.overrides.iter().find(|(k, _)| k == "vd_v").unwrap().1.as_float().unwrap();
        assert_eq!(cells[3].parse::<f64>().unwrap().to_bits(), vd.to_bits());
    }
    // Three different draws per grid case, the same three for both grid cases.
    assert_eq!(lines[1].split(',').nth(3), lines[4].split(',').nth(3));
    assert_ne!(lines[1].split(',').nth(3), lines[2].split(',').nth(3));
}
