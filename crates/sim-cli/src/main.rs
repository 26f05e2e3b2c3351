//! `sim-cli`: command-line shell over the evtraction engine (no physics here).

use clap::{Parser, Subcommand};
use evtraction::config::{self, ControllerKind, SpeedSource, Test1Config};
use evtraction::{EngineError, open_loop, output, test1};
use std::path::PathBuf;
use std::process::ExitCode;

/// Deterministic simulation of IPMSM traction drives (DTC/MTPA, SMC) — the scenarios of the paper.
#[derive(Parser)]
#[command(name = "sim-cli", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// Options shared by the closed-loop scenarios.
#[derive(clap::Args)]
struct Common {
    /// TOML config file: sections [motor], [mechanics], [inverter], [control], [scenario], [output];
    /// fields left out keep their defaults (see --print-config).
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Override one config field, e.g. --set control.torque_band_nm=0.25 (repeatable; applied last).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the full effective config as TOML and exit without running.
    #[arg(long)]
    print_config: bool,
}

#[derive(Subcommand)]
enum Cmd {
    /// Test 1 (spec §8.1): one motor, ramp to 400 rad/s, load 15 → 20 N·m at 0.4 s, 1.0 s.
    /// Writes metrics.json, trace.csv and trace.mcap into --out (default out/test1).
    Test1 {
        /// Switching controller (overrides control.controller).
        #[arg(long, value_enum)]
        controller: Option<ControllerArg>,
        /// Speed and angle source for the control loops (overrides control.speed_source).
        #[arg(long, value_enum)]
        speed_source: Option<SpeedSourceArg>,
        #[command(flatten)]
        common: Common,
    },
    /// Robustness suite: Test 1 with the controller's model wrong (R_s, Φ_f, L_q, L_d) and with
    /// current-sensor noise, for {encoder, mras} × {pure, hybrid}. Writes robustness.json and
    /// robustness.md into --out (default out/robustness).
    Robustness {
        #[command(flatten)]
        common: Common,
    },
    /// Drives the plant at a fixed mechanical speed with constant dq voltage from zero current and
    /// writes DIR/open_loop.csv (t_s,id_a,iq_a,torque_nm) every --dt seconds from 0 to --t-end.
    OpenLoop {
        /// Fixed mechanical speed Ω [rad/s].
        #[arg(long, allow_hyphen_values = true)]
        speed_mech: f64,
        /// d-axis voltage [V].
        #[arg(long, allow_hyphen_values = true)]
        vd: f64,
        /// q-axis voltage [V].
        #[arg(long, allow_hyphen_values = true)]
        vq: f64,
        /// Duration [s].
        #[arg(long, allow_hyphen_values = true)]
        t_end: f64,
        /// Output row interval [s] (the plant integrates with its own step h ≤ 5 µs).
        #[arg(long, allow_hyphen_values = true)]
        dt: f64,
        /// Motor preset: table1_reproduce (94 A, default) or table1_stated (100 A).
        #[arg(long, default_value = "table1_reproduce")]
        motor: String,
        /// Output directory (default out/open-loop).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ControllerArg {
    /// Conventional DTC (hysteresis + table).
    Dtc,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SpeedSourceArg {
    /// True speed and angle (ideal encoder).
    Encoder,
}

fn read_config<C: serde::Serialize + serde::de::DeserializeOwned + Default>(
    common: &Common,
    extra: &[(String, toml::Value)],
) -> Result<C, EngineError> {
    let text = match &common.config {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| EngineError::Parse(format!("cannot read {}: {e}", p.display())))?,
        None => String::new(),
    };
    let mut ov: Vec<(String, toml::Value)> = extra.to_vec();
    for s in &common.set {
        ov.push(config::parse_override(s)?);
    }
    config::load_toml(&text, &ov)
}

fn run(cli: Cli) -> Result<(), EngineError> {
    match cli.cmd {
        Cmd::Test1 { controller, speed_source, common } => {
            let mut extra = Vec::new();
            if let Some(c) = controller {
                let v = match c {
                    ControllerArg::Dtc => ControllerKind::Dtc,
                };
                extra.push(("control.controller".into(), toml::Value::try_from(v).expect("enum")));
            }
            if let Some(s) = speed_source {
                let v = match s {
                    SpeedSourceArg::Encoder => SpeedSource::Encoder,
                };
                extra.push(("control.speed_source".into(), toml::Value::try_from(v).expect("enum")));
            }
            let cfg: Test1Config = read_config(&common, &extra)?;
            if common.print_config {
                cfg.validate()?;
                print!("{}", config::to_toml(&cfg));
                return Ok(());
            }
            let out = common.out.unwrap_or_else(|| PathBuf::from("out/test1"));
            let (m, trace) = test1::run(cfg)?;
            output::write_all(&out, &m, &trace, "evtraction.test1.")?;
            let (pre, post) = (&m.windows.pre, &m.windows.post);
            println!(
                "test1  controller={:?} speed_source={:?}  T_s={} s",
                m.controller, m.speed_source, m.control_period_s
            );
            println!(
                "  speed   overshoot {:.3} %  settle(2%) {:.4} s  dip {:.3} rad/s  recovery {:.4} s",
                m.speed.overshoot_pct,
                m.speed.settling_time_2pct_s,
                m.speed.load_step_dip_rad_s,
                m.speed.load_step_recovery_s
            );
            for (n, w) in [("pre ", pre), ("post", post)] {
                println!(
                    "  {n} [{:.2},{:.2}) s: speed {:.3} rad/s  torque {:.3} N·m (ripple σ {:.2} %, pp {:.1} %)  flux {:.5} Wb (σ {:.2} %)  f_sw {:.0} Hz  I_rms {:.2} A",
                    w.t0_s,
                    w.t1_s,
                    w.speed_mean_rad_s,
                    w.torque_mean_nm,
                    w.torque_ripple_std_pct,
                    w.torque_ripple_pp_pct,
                    w.flux_mean_wb,
                    w.flux_ripple_std_pct,
                    w.switching_frequency_hz,
                    w.phase_current_rms_a
                );
            }
            println!("  outputs in {}", out.display());
            println!("trace_sha256 {}", m.trace_sha256);
        }
        Cmd::Robustness { common } => {
            let cfg: Test1Config = read_config(&common, &[])?;
            if common.print_config {
                cfg.validate()?;
                print!("{}", config::to_toml(&cfg));
                return Ok(());
            }
            let out = common.out.unwrap_or_else(|| PathBuf::from("out/robustness"));
            let results = evtraction::robustness::run(&cfg, |i, n, r| {
                eprintln!(
                    "[{i:>2}/{n}] {:?} {:<6} {:<12} {}",
                    r.speed_source,
                    r.flux_estimator,
                    r.perturbation.label,
                    if r.held { "held" } else { "LOST" }
                );
            })?;
            std::fs::create_dir_all(&out)?;
            output::write_json(&out.join("robustness.json"), &results)?;
            let md = evtraction::robustness::markdown(&results);
            std::fs::write(out.join("robustness.md"), &md)?;
            let held = results.iter().filter(|r| r.held).count();
            println!(
                "robustness: {held}/{} cases held; table in {}",
                results.len(),
                out.join("robustness.md").display()
            );
        }
        Cmd::OpenLoop { speed_mech, vd, vq, t_end, dt, motor, out } => {
            let motor = pmsm::MotorParams::preset(&motor)
                .ok_or_else(|| evtraction::error::config_err("motor", format!("unknown preset `{motor}`")))?;
            let cfg = open_loop::OpenLoopConfig {
                motor,
                speed_mech_rad_s: speed_mech,
                vd_v: vd,
                vq_v: vq,
                t_end_s: t_end,
                dt_s: dt,
                ..Default::default()
            };
            let rows = open_loop::run(&cfg)?;
            let out = out.unwrap_or_else(|| PathBuf::from("out/open-loop"));
            std::fs::create_dir_all(&out)?;
            let path = out.join("open_loop.csv");
            output::write_rows_csv(&path, "t_s,id_a,iq_a,torque_nm", &rows)?;
            println!("open-loop: {} rows written to {}", rows.len(), path.display());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
