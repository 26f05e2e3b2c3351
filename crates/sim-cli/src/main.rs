//! `sim-cli`: command-line shell over the evtraction engine (no physics here).

use clap::{Parser, Subcommand};
use evtraction::atomic;
use evtraction::config::{self, ControllerKind, DtncModel, SpeedSource, Test1Config};
use evtraction::error::read_text;
use evtraction::limits::{self, Limits};
use evtraction::scenario::{self, Scenario};
use evtraction::{EngineError, compare, dataset, open_loop, output, robustness, samples, sweep, training};
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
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
    /// TOML config file: sections [motor] (Test 1 also model = "flux_map" with flux_map_csv = PATH,
    /// docs/SATURATION.md), [mechanics], [inverter] (v_dc_v; Test 1 also dead_time_s,
    /// switch_v0_v, switch_r_on_ohm, diode_vf_v, all 0 = ideal by default; both tests
    /// [inverter.dc_link], one link per inverter in Test 2, docs/INVERTER.md), [control] (Test 1: field_weakening, docs/FIELD_WEAKENING.md;
    /// dead_time_compensation_s, docs/INVERTER.md),
    /// [scenario], [output], [integrator] (scheme = "fast", the default, or "reference", the v1.1
    /// scheme with the pinned digests), Test 2 also [speed_observer] (kind = "mechanical", the
    /// default sensorless speed, or "mras"; bandwidth_rad_s, loop_filter_tau_s, docs/TEST2.md);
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
    #[command(flatten)]
    limits: LimitArgs,
}

/// Caps on the size of a run (also `[limits]` in the config; a flag wins over the config).
#[derive(clap::Args, Clone, Copy, Default)]
struct LimitArgs {
    /// Refuse a run of more than N simulation steps (control steps; open-loop: RK4 steps)
    /// [default 50000000].
    #[arg(long, value_name = "N")]
    max_steps: Option<u64>,
    /// Refuse a run whose kept trace needs more than N MiB of memory [default 4096].
    #[arg(long, value_name = "N")]
    max_trace_mb: Option<u64>,
}

impl LimitArgs {
    fn over(&self, mut l: Limits) -> Limits {
        if let Some(n) = self.max_steps {
            l.max_steps = n;
        }
        if let Some(n) = self.max_trace_mb {
            l.max_trace_mb = n;
        }
        l
    }
}

/// The drive flags of `test1` and `test1-fw`: the same flags and overrides, their help worded by
/// `H` for each scenario's defaults.
#[derive(clap::Args)]
struct DriveArgs<H: DriveHelp> {
    #[arg(long, value_enum, help = H::CONTROLLER)]
    controller: Option<ControllerArg>,
    #[arg(long, value_enum, help = H::SPEED_SOURCE)]
    speed_source: Option<SpeedSourceArg>,
    #[arg(long, value_name = "FILE.json", help = H::MODEL)]
    model: Option<PathBuf>,
    #[arg(skip)]
    wording: PhantomData<H>,
}

/// The help lines of [`DriveArgs`], which name the scenario's defaults (as clap shows a doc
/// comment: one line, no closing period).
trait DriveHelp {
    /// `--controller`.
    const CONTROLLER: &'static str;
    /// `--speed-source`.
    const SPEED_SOURCE: &'static str;
    /// `--model`.
    const MODEL: &'static str;
}

/// [`DriveArgs`] of `test1`.
struct Test1Help;

impl DriveHelp for Test1Help {
    const CONTROLLER: &'static str =
        "Switching controller (overrides control.controller; default dtnc, the paper's)";
    const SPEED_SOURCE: &'static str =
        "Speed and angle source for the control loops (overrides control.speed_source)";
    const MODEL: &'static str = "Weights document for dtnc/ann_pwm (default: the committed model named by \
        control.dtnc_model, i.e. models/dtnc-raw.json)";
}

/// [`DriveArgs`] of `test1-fw`.
struct Test1FwHelp;

impl DriveHelp for Test1FwHelp {
    const CONTROLLER: &'static str = "Switching controller (overrides control.controller; default dtc)";
    const SPEED_SOURCE: &'static str =
        "Speed and angle source (overrides control.speed_source; default encoder)";
    const MODEL: &'static str =
        "Weights document for dtnc/ann_pwm (default: the committed model of control.dtnc_model)";
}

impl<H: DriveHelp> DriveArgs<H> {
    /// The overrides of the `--controller` and `--speed-source` flags.
    fn overrides(&self) -> Vec<(String, toml::Value)> {
        let mut extra = Vec::new();
        if let Some(c) = self.controller {
            extra.push(override_of("control.controller", controller_kind(c)));
        }
        if let Some(s) = self.speed_source {
            let v = match s {
                SpeedSourceArg::Encoder => SpeedSource::Encoder,
                SpeedSourceArg::Mras => SpeedSource::Mras,
            };
            extra.push(override_of("control.speed_source", v));
        }
        extra
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Test 1 (spec §8.1): one motor, ramp to 400 rad/s, load 15 → 20 N·m at 0.4 s, 1.0 s.
    /// Writes config.toml, metrics.json, trace.csv and trace.mcap into --out (default out/test1).
    Test1 {
        #[command(flatten)]
        drive: DriveArgs<Test1Help>,
        /// Processor-in-the-loop: the controller (f32) runs on an emulated Cortex-M4F, the plant
        /// on the host (image: $EVTRACTION_FW_IMAGE, else target/fw from scripts/fw-size.sh).
        #[arg(long, value_enum)]
        pil: Option<PilArg>,
        #[command(flatten)]
        common: Common,
    },
    /// Test 1 with field weakening above base speed (docs/FIELD_WEAKENING.md): conventional DTC
    /// with the encoder, ramp at 1000 rad/s² to 700 rad/s (1.5 × the base speed 466.81 rad/s),
    /// load 5 → 10 N·m at 1.0 s, 1.3 s; metrics add flux against the voltage limit and the time
    /// on the torque limit. Writes the Test 1 outputs into --out (default out/test1-fw).
    Test1Fw {
        #[command(flatten)]
        drive: DriveArgs<Test1FwHelp>,
        #[command(flatten)]
        common: Common,
    },
    /// Test 2 (spec vehicle §6.2/§6.3): four in-wheel motors on two shared inverters (master–slave
    /// DTC), electric differential, right then left turn, 24 s. Writes config.toml, metrics.json,
    /// trace.csv and trace.mcap into --out (default out/test2).
    Test2 {
        /// Scenario variant (overrides scenario.variant): paper (from rest, 2 m/s) or hs (20 m/s).
        #[arg(long, value_enum)]
        variant: Option<Test2VariantArg>,
        /// Processor-in-the-loop: both inverters' pair controllers (f32) run on an emulated
        /// Cortex-M4F, the motors and the vehicle on the host (image as for `test1 --pil`).
        #[arg(long, value_enum)]
        pil: Option<PilArg>,
        #[command(flatten)]
        common: Common,
    },
    /// Robustness suite: Test 1 with the controller's model wrong (R_s, Φ_f, L_q, L_d) and with
    /// current-sensor noise, the plant on the saturated flux map, and uncompensated inverter dead
    /// time with device drops, for {encoder, mras} × {pure, hybrid}. Writes robustness.json and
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
    /// optional `[base]` config, a `[grid]` of dotted keys → value lists and an optional
    /// `[samples]` table of seeded Monte-Carlo draws (`n`, `seed`, `[samples.fields]` of
    /// dotted key → `{ dist = "uniform"|"normal"|"tolerance", … }`, see docs/MONTE_CARLO.md).
    /// Writes sweep.json and sweep.csv into --out (default out/sweep); results do not depend on
    /// --threads.
    Sweep {
        /// The sweep file.
        #[arg(long, value_name = "SWEEP.toml")]
        config: PathBuf,
        /// Worker threads (0 = all cores; at most 4 × the cores, more is capped with a warning).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Write the results and exit 0 even when a case fails (its row carries the error);
        /// without it a failed case makes the sweep exit 1 (the results are still written).
        #[arg(long)]
        keep_going: bool,
        /// Refuse a sweep of more than N cases [default 10000; also `[limits] max_cases`].
        #[arg(long, value_name = "N")]
        max_cases: Option<u64>,
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Trains the DTNC network (spec §7): generates the data set from conventional-DTC runs
    /// (Classic zero vectors, sensored), balances it per (sector, c_ψ, c_T) cell, trains the MLP by
    /// Levenberg–Marquardt with a validation early stop, and writes the weights document to --out
    /// plus a report (`<out>.report.json`). Progress (epoch, MSE, μ) goes to stderr.
    TrainDtnc {
        /// Angle encoding: raw (3-10-10-3, the paper's) or sincos (4-10-10-3).
        #[arg(long, value_enum, default_value = "raw")]
        encoding: EncodingArg,
        /// Weights file to write (default out/models/dtnc-<encoding>.json; the committed networks
        /// in models/ are only replaced when named here).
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
        #[command(flatten)]
        limits: LimitArgs,
    },
    /// Reads and checks a flux-map CSV (docs/SATURATION.md) and prints its MTPA curve as CSV
    /// (current_a,beta_deg,i_d_a,i_q_a,torque_nm,flux_wb) from 0 to --i-max; the grid and the
    /// reciprocity check go to stderr.
    FluxMap {
        /// The flux-map CSV.
        #[arg(long, value_name = "FILE.csv")]
        csv: PathBuf,
        /// Largest current magnitude |i| [A] of the curve.
        #[arg(long, default_value_t = 94.0)]
        i_max: f64,
        /// Points of the curve (≥ 2).
        #[arg(long, default_value_t = 48)]
        points: usize,
        /// Pole pairs p.
        #[arg(long, default_value_t = 3)]
        pole_pairs: u32,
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
    /// DTNC: the MLP replaces hysteresis and table.
    Dtnc,
    /// MLP outputs as per-leg PWM duty cycles.
    AnnPwm,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PilArg {
    /// QEMU `mps2-an386` (qemu-system-arm).
    Qemu,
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

type Result<T = ()> = std::result::Result<T, EngineError>;

/// A scenario's config as the CLI gives it.
struct Source {
    /// The config text of `--config` without its `[limits]` (empty when not given).
    text: String,
    /// `extra` from the subcommand's own flags, then every `--set` but `limits.*`.
    ov: Vec<(String, toml::Value)>,
    /// `[limits]` and `--set limits.*` over the defaults, then the limit flags.
    limits: Limits,
}

fn config_source(common: &Common, extra: Vec<(String, toml::Value)>) -> Result<Source> {
    let text = match &common.config {
        Some(p) => read_text(p, "read config")?,
        None => String::new(),
    };
    let mut ov = extra;
    for s in &common.set {
        ov.push(config::parse_override(s)?);
    }
    let (text, ov, limits) = limits::split(&text, &ov, Limits::default())?;
    Ok(Source { text, ov, limits: common.limits.over(limits) })
}

fn override_of<T: serde::Serialize>(key: &str, v: T) -> (String, toml::Value) {
    (key.to_string(), toml::Value::try_from(v).expect("config enums serialise"))
}

fn controller_kind(c: ControllerArg) -> ControllerKind {
    match c {
        ControllerArg::Dtc => ControllerKind::Dtc,
        ControllerArg::Dtnc => ControllerKind::Dtnc,
        ControllerArg::AnnPwm => ControllerKind::AnnPwm,
    }
}

fn test1_config(common: &Common) -> Result<(Test1Config, Limits)> {
    let src = config_source(common, Vec::new())?;
    Ok((config::load_test1(&src.text, &src.ov)?, src.limits))
}

/// Creates `dir` (and its parents) and checks a file can be written in it: done before any
/// simulation, so a bad `--out` costs nothing.
fn out_dir(dir: &Path) -> Result {
    atomic::check_dir(dir)
}

/// A registry scenario from the CLI: `--print-config`, or run, write the outputs into `--out`
/// and print the summary and the digest.
fn run_scenario(
    sc: &Scenario,
    common: &Common,
    extra: Vec<(String, toml::Value)>,
    weights: Option<&Path>,
) -> Result {
    let Source { text, ov, limits } = config_source(common, extra)?;
    if common.print_config {
        print!("{}", sc.effective_config(&text, &ov)?);
        return Ok(());
    }
    let weights = weights.map(|p| read_text(p, "read weights document")).transpose()?;
    sc.effective_config(&text, &ov)?;
    limits::check(sc.name, &text, &ov, &limits)?;
    if sc.name == "test1" {
        // A flux map is read and checked before the run; a reciprocity mismatch is reported.
        let cfg: Test1Config = config::load_test1(&text, &ov)?;
        if let Some((_, Some(w))) = cfg.motor.load_flux_map()? {
            eprintln!("warning: {w}");
        }
    }
    let out = common.out.clone().unwrap_or_else(|| Path::new("out").join(sc.name));
    out_dir(&out)?;
    let wall = std::time::Instant::now();
    let run = sc.run_for_outputs(&text, &ov, weights.as_deref())?;
    let secs = wall.elapsed().as_secs_f64();
    output::write_run(&out, &run, sc.schema_prefix)?;
    print!("{}", run.summary);
    println!("  {:.2} s wall; outputs in {}", secs, out.display());
    println!("trace_sha256 {}", run.digest);
    Ok(())
}

fn cmd_test1(drive: DriveArgs<Test1Help>, pil: Option<PilArg>, common: Common) -> Result {
    let extra = drive.overrides();
    if let Some(PilArg::Qemu) = pil {
        return cmd_test1_pil(&common, extra, drive.model.is_some());
    }
    run_scenario(scenario::find("test1")?, &common, extra, drive.model.as_deref())
}

/// `test1 --pil qemu`: the run with the controller on the target, its outputs and counters.
fn cmd_test1_pil(common: &Common, extra: Vec<(String, toml::Value)>, has_model: bool) -> Result {
    if has_model {
        return Err(evtraction::error::config_err(
            "dtnc_weights",
            "the PIL firmware embeds models/dtnc-raw.json",
        ));
    }
    cmd_pil("test1", common, extra, evtraction::pil::run_test1)
}

/// A processor-in-the-loop runner ([`evtraction::pil::run_test1`], [`evtraction::pil::run_test2`]).
type PilRun =
    fn(
        &str,
        &[(String, toml::Value)],
        &evtraction::pil::PilOptions,
    ) -> evtraction::error::Result<(evtraction::scenario::RunOutput, evtraction::pil::TargetStats)>;

/// The PIL run of `scenario` with `run` (`test1 --pil`, `test2 --pil`): outputs and counters.
fn cmd_pil(
    scenario: &'static str,
    common: &Common,
    extra: Vec<(String, toml::Value)>,
    run: PilRun,
) -> Result {
    let Source { text, ov, limits } = config_source(common, extra)?;
    limits::check(scenario, &text, &ov, &limits)?;
    let out = common.out.clone().unwrap_or_else(|| Path::new("out").join(format!("{scenario}-pil")));
    out_dir(&out)?;
    let wall = std::time::Instant::now();
    let (run, stats) = run(&text, &ov, &evtraction::pil::PilOptions::default())?;
    let secs = wall.elapsed().as_secs_f64();
    output::write_run(&out, &run, &format!("evtraction.{scenario}."))?;
    print!("{}", run.summary);
    println!("{stats}");
    println!("  {:.2} s wall; outputs in {}", secs, out.display());
    println!("trace_sha256 {}", run.digest);
    Ok(())
}

fn cmd_test2(variant: Option<Test2VariantArg>, pil: Option<PilArg>, common: Common) -> Result {
    let extra = variant
        .map(|v| match v {
            Test2VariantArg::Paper => override_of("scenario.variant", "paper"),
            Test2VariantArg::Hs => override_of("scenario.variant", "hs"),
        })
        .into_iter()
        .collect();
    if let Some(PilArg::Qemu) = pil {
        return cmd_pil("test2", &common, extra, evtraction::pil::run_test2);
    }
    run_scenario(scenario::find("test2")?, &common, extra, None)
}

fn cmd_robustness(controller: ControllerArg, common: Common) -> Result {
    let Source { text, mut ov, limits } = config_source(&common, Vec::new())?;
    ov.insert(0, override_of("control.controller", controller_kind(controller)));
    let cfg: Test1Config = config::load_test1(&text, &ov)?;
    cfg.validate()?;
    if common.print_config {
        print!("{}", config::to_toml(&cfg));
        return Ok(());
    }
    limits::Estimate::test1(&cfg).check(&limits)?;
    let out = common.out.unwrap_or_else(|| PathBuf::from("out/robustness"));
    out_dir(&out)?;
    let results = robustness::run(&cfg, |i, n, r| {
        let held = if r.held { "held" } else { "LOST" };
        eprintln!(
            "[{i:>2}/{n}] {:?} {:<6} {:<12} {held}",
            r.speed_source, r.flux_estimator, r.perturbation.label
        );
    })?;
    let md_path = out.join("robustness.md");
    output::write_files(
        &out,
        "robustness",
        None,
        &[
            ("robustness.json", &output::json_text(&results)),
            ("robustness.md", &robustness::markdown(&results)),
        ],
    )?;
    let held = results.iter().filter(|r| r.held).count();
    println!("robustness: {held}/{} cases held; table in {}", results.len(), md_path.display());
    Ok(())
}

fn cmd_compare(common: Common) -> Result {
    let (cfg, limits) = test1_config(&common)?;
    cfg.validate()?;
    limits::Estimate::test1(&cfg).check(&limits)?;
    let out = common.out.unwrap_or_else(|| PathBuf::from("out/compare"));
    out_dir(&out)?;
    let rows = compare::run(&cfg)?;
    let md = compare::markdown(&rows);
    output::write_files(
        &out,
        "compare-dtc",
        None,
        &[("compare.json", &output::json_text(&rows)), ("compare.md", &md)],
    )?;
    print!("{md}");
    Ok(())
}

struct SweepArgs {
    config: PathBuf,
    threads: usize,
    out: Option<PathBuf>,
    keep_going: bool,
    max_cases: Option<u64>,
    limits: LimitArgs,
}

fn cmd_sweep(a: SweepArgs) -> Result {
    let mut file = samples::SweepFile::from_toml(&read_text(&a.config, "read sweep file")?)?;
    file.spec.limits = a.limits.over(file.spec.limits);
    if let Some(n) = a.max_cases {
        file.spec.limits.max_cases = n;
    }
    let cases = file.validate()?;
    let spec = &file.spec;
    let out = a.out.unwrap_or_else(|| PathBuf::from("out/sweep"));
    out_dir(&out)?;
    let (threads, warning) = limits::threads(a.threads);
    if let Some(w) = warning {
        eprintln!("warning: {w}");
    }
    eprintln!("sweep: {} cases of {} on {threads} threads", cases.len(), spec.scenario);
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let rows = samples::run_cases(&spec.scenario, &spec.base, &cases, threads, &|done, total| {
        if !tty {
            return;
        }
        let w = 40;
        let filled = done * w / total.max(1);
        eprint!("\r[{}{}] {done}/{total}", "#".repeat(filled), " ".repeat(w - filled));
        if done == total {
            eprintln!();
        }
    })?;
    let csv_path = out.join("sweep.csv");
    output::write_files(
        &out,
        "sweep",
        None,
        &[("sweep.json", &output::json_text(&rows)), ("sweep.csv", &sweep::to_csv(&rows))],
    )?;
    let failed: Vec<_> = rows.iter().filter(|r| r.error.is_some()).collect();
    println!("sweep: {} cases, {} failed; {}", rows.len(), failed.len(), csv_path.display());
    match failed.first() {
        Some(r) if !a.keep_going => Err(EngineError::SweepFailed {
            failed: failed.len(),
            total: rows.len(),
            first: format!("case {}: {}", r.case, r.error.as_deref().unwrap_or_default()),
        }),
        _ => Ok(()),
    }
}

struct TrainArgs {
    encoding: EncodingArg,
    out: Option<PathBuf>,
    epochs: u32,
    seed: u64,
    max_per_cell: usize,
    config: Option<PathBuf>,
}

fn cmd_train_dtnc(a: TrainArgs) -> Result {
    let common = Common {
        config: a.config,
        set: vec![],
        out: None,
        print_config: false,
        limits: LimitArgs::default(),
    };
    let (base, _) = test1_config(&common)?;
    base.validate()?;
    let (enc, name) = match a.encoding {
        EncodingArg::Raw => (DtncModel::Raw, "raw"),
        EncodingArg::Sincos => (DtncModel::SinCos, "sincos"),
    };
    let out = a.out.unwrap_or_else(|| PathBuf::from(format!("out/models/dtnc-{name}.json")));
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        out_dir(dir)?;
    }
    let spec = dataset::DatasetSpec { max_per_cell: a.max_per_cell, ..Default::default() };
    let mut settings = training::default_settings(&base);
    settings.epochs = a.epochs;
    settings.seed = a.seed;
    eprintln!("generating the data set from conventional-DTC runs ...");
    let ds = dataset::generate(&base, &spec)?;
    eprintln!(
        "{} samples logged, {} kept after balancing (digest {})",
        ds.raw_samples,
        ds.inputs.len(),
        &ds.digest[..16]
    );
    let t = training::train_on(&ds, enc, &settings, &mut |e| {
        let rejected = if e.accepted { "" } else { "  (rejected)" };
        let val = e.val_mse.unwrap_or(f64::NAN);
        eprintln!("epoch {:>4}  mse {:.6e}  val {val:.6e}  mu {:.1e}{rejected}", e.epoch, e.train_mse, e.mu);
    })?;
    output::write_file(&out, |w| w.write_all(t.json.as_bytes()))?;
    let rep_path = out.with_extension("report.json");
    output::write_json(&rep_path, &t.report)?;
    let r = &t.report;
    println!(
        "train-dtnc {name}: {} epochs ({}), validation bit accuracy {:.4}, state accuracy {:.4} (|θ_s| > 150°: {:.4})",
        r.epochs,
        r.stop,
        r.validation_bit_accuracy,
        r.validation_state_accuracy,
        r.validation_state_accuracy_near_pi
    );
    println!("weights {} (sha256 {}), report {}", out.display(), r.content_hash, rep_path.display());
    Ok(())
}

fn cmd_open_loop(cfg: open_loop::OpenLoopConfig, out: Option<PathBuf>, limits: Limits) -> Result {
    cfg.validate()?;
    limits::Estimate::open_loop(&cfg).check(&limits)?;
    let out = out.unwrap_or_else(|| PathBuf::from("out/open-loop"));
    out_dir(&out)?;
    let rows = open_loop::run(&cfg)?;
    let path = out.join("open_loop.csv");
    let csv = output::rows_csv_text("t_s,id_a,iq_a,torque_nm", &rows);
    output::write_files(&out, "open-loop", None, &[("open_loop.csv", &csv)])?;
    println!("open-loop: {} rows written to {}", rows.len(), path.display());
    Ok(())
}

fn run(cli: Cli) -> Result {
    match cli.cmd {
        Cmd::Test1 { drive, pil, common } => cmd_test1(drive, pil, common),
        Cmd::Test1Fw { drive, common } => {
            run_scenario(scenario::find("test1-fw")?, &common, drive.overrides(), drive.model.as_deref())
        }
        Cmd::Test2 { variant, pil, common } => cmd_test2(variant, pil, common),
        Cmd::Robustness { controller, common } => cmd_robustness(controller, common),
        Cmd::CompareDtc { common } => cmd_compare(common),
        Cmd::Sweep { config, threads, out, keep_going, max_cases, limits } => {
            cmd_sweep(SweepArgs { config, threads, out, keep_going, max_cases, limits })
        }
        Cmd::TrainDtnc { encoding, out, epochs, seed, max_per_cell, config } => {
            cmd_train_dtnc(TrainArgs { encoding, out, epochs, seed, max_per_cell, config })
        }
        Cmd::OpenLoop { speed_mech, vd, vq, t_end, dt, motor, out, limits } => {
            let motor = pmsm::MotorParams::preset(&motor)
                .ok_or_else(|| evtraction::error::config_err("motor", format!("unknown preset `{motor}`")))?;
            let cfg = open_loop::OpenLoopConfig {
                motor: config::MotorConfig::linear(motor),
                speed_mech_rad_s: speed_mech,
                vd_v: vd,
                vq_v: vq,
                t_end_s: t_end,
                dt_s: dt,
                ..Default::default()
            };
            cmd_open_loop(cfg, out, limits.over(Limits::default()))
        }
        Cmd::FluxMap { csv, i_max, points, pole_pairs } => cmd_flux_map(&csv, i_max, points, pole_pairs),
    }
}

fn cmd_flux_map(csv: &Path, i_max: f64, points: usize, pole_pairs: u32) -> Result {
    let field = |m: String| evtraction::error::config_err("--csv", m);
    let text = read_text(csv, "read flux map")?;
    let map =
        pmsm::fluxmap::FluxMap::from_csv_str(&text).map_err(|e| field(format!("{}: {e}", csv.display())))?;
    if !(i_max.is_finite() && i_max > 0.0) || points < 2 || pole_pairs == 0 {
        return Err(evtraction::error::config_err(
            "--i-max",
            "needs i_max > 0, points >= 2, pole_pairs >= 1",
        ));
    }
    let (d, q) = (map.i_d_axis(), map.i_q_axis());
    eprintln!(
        "{}: {} x {} grid, i_d in [{}, {}] A, i_q in [{}, {}] A; reciprocity {}",
        csv.display(),
        d.len(),
        q.len(),
        d[0],
        d[d.len() - 1],
        q[0],
        q[q.len() - 1],
        map.reciprocity()
    );
    let mut out = String::from("current_a,beta_deg,i_d_a,i_q_a,torque_nm,flux_wb\n");
    for p in map.mtpa_curve(pole_pairs as f64, i_max, points) {
        out.push_str(&format!(
            "{},{},{},{},{},{}\n",
            p.current_a,
            p.beta_rad.to_degrees(),
            p.i.d,
            p.i.q,
            p.torque_nm,
            p.flux_wb
        ));
    }
    print!("{out}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    atomic::signals::install();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e @ EngineError::Interrupted { .. }) => {
            eprintln!("error: {e}");
            ExitCode::from(130)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
