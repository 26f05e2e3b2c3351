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
        /// Weights document for dtnc/ann_pwm (default: the committed model named by
        /// control.dtnc_model, i.e. models/dtnc-raw.json).
        #[arg(long, value_name = "FILE.json")]
        model: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
    /// Test 2 (spec vehicle §6.2/§6.3): four in-wheel motors on two shared inverters (master–slave
    /// DTC), electric differential, right then left turn, 24 s. Writes metrics.json, trace.csv and
    /// trace.mcap into --out (default out/test2).
    Test2 {
        /// Scenario variant (overrides scenario.variant): paper (from rest, 2 m/s) or hs (20 m/s).
        #[arg(long, value_enum)]
        variant: Option<Test2VariantArg>,
        #[command(flatten)]
        common: Common,
    },
    /// Robustness suite: Test 1 with the controller's model wrong (R_s, Φ_f, L_q, L_d) and with
    /// current-sensor noise, for {encoder, mras} × {pure, hybrid}. Writes robustness.json and
    /// robustness.md into --out (default out/robustness).
    Robustness {
        /// Switching controller of every case.
        #[arg(long, value_enum, default_value = "dtc")]
        controller: ControllerArg,
        #[command(flatten)]
        common: Common,
    },
    /// Conventional DTC vs DTNC (raw, sincos) vs AnnPwm on Test 1 at equal control period, then DTC
    /// re-tuned (both hysteresis bands scaled) to the raw DTNC's switching frequency (spec §7.3).
    /// Writes compare.json and compare.md into --out (default out/compare).
    CompareDtc {
        #[command(flatten)]
        common: Common,
    },
    /// Runs a grid of scenario variants across threads: SWEEP.toml has `scenario = "test1"`, an
    /// optional `[base]` config and a `[grid]` of dotted keys → value lists. Writes sweep.json and
    /// sweep.csv into --out (default out/sweep); results do not depend on --threads.
    Sweep {
        /// The sweep file.
        #[arg(long, value_name = "SWEEP.toml")]
        config: PathBuf,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Trains the DTNC network (spec §7): generates the data set from conventional-DTC runs
    /// (Classic zero vectors, sensored), balances it per (sector, c_ψ, c_T) cell, trains the MLP by
    /// Levenberg–Marquardt with a validation early stop, and writes the weights document to --out
    /// plus a report (`<out>.report.json`). Progress (epoch, MSE, μ) goes to stderr.
    TrainDtnc {
        /// Angle encoding: raw (3-10-10-3, the paper's) or sincos (4-10-10-3).
        #[arg(long, value_enum, default_value = "raw")]
        encoding: EncodingArg,
        /// Weights file to write (default models/dtnc-<encoding>.json).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
        /// Maximum epochs (trainlm default 1000).
        #[arg(long, default_value_t = 1000)]
        epochs: u32,
        /// PRNG seed of the initialisation.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// At most this many samples per (sector, c_ψ, c_T) cell.
        #[arg(long, default_value_t = 2000)]
        max_per_cell: usize,
        /// TOML config of the machine and bands the data come from (Test 1 format).
        #[arg(long, value_name = "FILE.toml")]
        config: Option<PathBuf>,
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
enum Test2VariantArg {
    /// `test2.paper`: from rest to 2.0 m/s, peak 0.05 rad, kinematic ED.
    Paper,
    /// `test2.hs`: flying start at 20 m/s, peak 0.02 rad, steady-state-yaw ED.
    Hs,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ControllerArg {
    /// Conventional DTC (hysteresis + table).
    Dtc,
    /// DTNC: the MLP replaces hysteresis and table (default).
    Dtnc,
    /// MLP outputs as per-leg PWM duty cycles.
    AnnPwm,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum EncodingArg {
    /// Inputs (e_T, e_ψ, θ_s).
    Raw,
    /// Inputs (e_T, e_ψ, sin θ_s, cos θ_s).
    Sincos,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SpeedSourceArg {
    /// True speed and angle (ideal encoder).
    Encoder,
    /// Sensorless: MRAS estimates (default).
    Mras,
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
        Cmd::Test1 { controller, speed_source, model, common } => {
            let mut extra = Vec::new();
            if let Some(c) = controller {
                let v = match c {
                    ControllerArg::Dtc => ControllerKind::Dtc,
                    ControllerArg::Dtnc => ControllerKind::Dtnc,
                    ControllerArg::AnnPwm => ControllerKind::AnnPwm,
                };
                extra.push(("control.controller".into(), toml::Value::try_from(v).expect("enum")));
            }
            if let Some(s) = speed_source {
                let v = match s {
                    SpeedSourceArg::Encoder => SpeedSource::Encoder,
                    SpeedSourceArg::Mras => SpeedSource::Mras,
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
            let net = match &model {
                Some(p) => Some(evtraction::models::parse(
                    &std::fs::read_to_string(p)
                        .map_err(|e| EngineError::Parse(format!("cannot read {}: {e}", p.display())))?,
                )?),
                None => None,
            };
            let (m, trace) = test1::run_with_network(cfg, net)?;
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
        Cmd::Test2 { variant, common } => run_test2(variant, common)?,
        Cmd::Robustness { controller, common } => {
            let c = match controller {
                ControllerArg::Dtc => ControllerKind::Dtc,
                ControllerArg::Dtnc => ControllerKind::Dtnc,
                ControllerArg::AnnPwm => ControllerKind::AnnPwm,
            };
            let extra = vec![("control.controller".to_string(), toml::Value::try_from(c).expect("enum"))];
            let cfg: Test1Config = read_config(&common, &extra)?;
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
        Cmd::CompareDtc { common } => {
            let cfg: Test1Config = read_config(&common, &[])?;
            cfg.validate()?;
            let out = common.out.unwrap_or_else(|| PathBuf::from("out/compare"));
            let rows = evtraction::compare::run(&cfg)?;
            std::fs::create_dir_all(&out)?;
            output::write_json(&out.join("compare.json"), &rows)?;
            let md = evtraction::compare::markdown(&rows);
            std::fs::write(out.join("compare.md"), &md)?;
            print!("{md}");
        }
        Cmd::Sweep { config: path, threads, out } => {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| EngineError::Parse(format!("cannot read {}: {e}", path.display())))?;
            let spec = evtraction::sweep::SweepSpec::from_toml(&text)?;
            let n = spec.cases().len();
            eprintln!("sweep: {n} cases of {}", spec.scenario);
            let rows = evtraction::sweep::run(&spec, threads, &|done, total| {
                let w = 40;
                let filled = done * w / total.max(1);
                eprint!("\r[{}{}] {done}/{total}", "#".repeat(filled), " ".repeat(w - filled));
                if done == total {
                    eprintln!();
                }
            })?;
            let out = out.unwrap_or_else(|| PathBuf::from("out/sweep"));
            std::fs::create_dir_all(&out)?;
            output::write_json(&out.join("sweep.json"), &rows)?;
            std::fs::write(out.join("sweep.csv"), evtraction::sweep::to_csv(&rows))?;
            let failed = rows.iter().filter(|r| r.error.is_some()).count();
            println!("sweep: {} cases, {failed} failed; {}", rows.len(), out.join("sweep.csv").display());
        }
        Cmd::TrainDtnc { encoding, out, epochs, seed, max_per_cell, config: cfg_path } => {
            let common = Common { config: cfg_path, set: vec![], out: None, print_config: false };
            let base: Test1Config = read_config(&common, &[])?;
            base.validate()?;
            let (enc, name) = match encoding {
                EncodingArg::Raw => (config::DtncModel::Raw, "raw"),
                EncodingArg::Sincos => (config::DtncModel::SinCos, "sincos"),
            };
            let out = out.unwrap_or_else(|| PathBuf::from(format!("models/dtnc-{name}.json")));
            let spec = evtraction::dataset::DatasetSpec { max_per_cell, ..Default::default() };
            let mut settings = evtraction::training::default_settings(&base);
            settings.epochs = epochs;
            settings.seed = seed;
            eprintln!("generating the data set from conventional-DTC runs ...");
            let ds = evtraction::dataset::generate(&base, &spec)?;
            eprintln!(
                "{} samples logged, {} kept after balancing (digest {})",
                ds.raw_samples,
                ds.inputs.len(),
                &ds.digest[..16]
            );
            let t = evtraction::training::train_on(&ds, enc, &settings, &mut |e| {
                eprintln!(
                    "epoch {:>4}  mse {:.6e}  val {:.6e}  mu {:.1e}{}",
                    e.epoch,
                    e.train_mse,
                    e.val_mse.unwrap_or(f64::NAN),
                    e.mu,
                    if e.accepted { "" } else { "  (rejected)" }
                );
            })?;
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)?;
            }
            std::fs::write(&out, &t.json)?;
            let rep_path = out.with_extension("report.json");
            output::write_json(&rep_path, &t.report)?;
            println!(
                "train-dtnc {name}: {} epochs ({}), validation bit accuracy {:.4}, state accuracy {:.4} (|θ_s| > 150°: {:.4})",
                t.report.epochs,
                t.report.stop,
                t.report.validation_bit_accuracy,
                t.report.validation_state_accuracy,
                t.report.validation_state_accuracy_near_pi
            );
            println!(
                "weights {} (sha256 {}), report {}",
                out.display(),
                t.report.content_hash,
                rep_path.display()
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

fn run_test2(variant: Option<Test2VariantArg>, common: Common) -> Result<(), EngineError> {
    use evtraction::test2;
    let mut extra = Vec::new();
    if let Some(v) = variant {
        let name = match v {
            Test2VariantArg::Paper => "paper",
            Test2VariantArg::Hs => "hs",
        };
        extra.push(("scenario.variant".to_string(), toml::Value::String(name.into())));
    }
    let text = match &common.config {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| EngineError::Parse(format!("cannot read {}: {e}", p.display())))?,
        None => String::new(),
    };
    for s in &common.set {
        extra.push(config::parse_override(s)?);
    }
    let cfg = test2::load_config(&text, &extra)?;
    if common.print_config {
        cfg.validate()?;
        print!("{}", config::to_toml(&cfg));
        return Ok(());
    }
    let out = common.out.unwrap_or_else(|| PathBuf::from("out/test2"));
    let wall = std::time::Instant::now();
    let (m, trace) = test2::run(cfg)?;
    let secs = wall.elapsed().as_secs_f64();
    output::write_all(&out, &m, &trace, "evtraction.test2.")?;
    println!(
        "test2  variant={} speed_source={:?} master={:?}  T_s={} s  {} steps in {:.2} s wall",
        m.variant, m.speed_source, m.master_selection, m.control_period_s, m.steps, secs
    );
    let s = &m.straight;
    println!(
        "  straight [{:.1},{:.1}) s: v_x {:.4} m/s (error {:+.2e})  T_em {:.2}/{:.2}/{:.2}/{:.2} N·m",
        s.t0_s,
        s.t1_s,
        s.speed_mean_mps,
        s.speed_error_mean_mps,
        s.torque_mean_nm[0],
        s.torque_mean_nm[1],
        s.torque_mean_nm[2],
        s.torque_mean_nm[3]
    );
    for t in &m.turns {
        println!(
            "  {:5} turn [{:.1},{:.1}) s: r {:+.5} rad/s (linear {:+.5})  a_y {:+.4} m/s²  outer/inner {:.5} (command {:.5})  outer ΔF_z {:+.1} N",
            t.direction,
            t.t0_s,
            t.t1_s,
            t.yaw_rate_mean_radps,
            t.yaw_rate_linear_radps,
            t.lateral_accel_mean_mps2,
            t.outer_inner_speed_ratio,
            t.outer_inner_speed_ratio_command,
            t.outer_load_gain_n
        );
    }
    for i in &m.inverters {
        println!(
            "  inverter {:5}: master switches {}  final M{}  slave |ΔΩ| max {:.4} rad/s (after 1 s {:.4})  DC energy {:.1} J",
            i.side,
            i.master_switches,
            i.master_final,
            i.slave_speed_diff_max_rad_s,
            i.slave_speed_diff_max_after_1s_rad_s,
            i.dc_energy_j
        );
    }
    println!(
        "  friction use max {:.4}  ΣF_z error max {:.1e}  energy residual {:.2e} (relative)",
        m.friction_utilisation_max, m.sum_fz_rel_error_max, m.energy_balance_residual_rel
    );
    println!("  outputs in {}", out.display());
    println!("trace_sha256 {}", m.trace_sha256);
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
