//! Processor-in-the-loop: the f64 plant on the host, the controller on an emulated Cortex-M4F
//! (`crates/fw` on QEMU `mps2-an386`), one [`dtc::link`] frame exchange per control period over
//! the board's UART0 (QEMU `-serial stdio`, the child's stdin/stdout). Test 1 ([`run_test1`]):
//! one drive. Test 2 ([`run_test2`]): both inverters' master–slave pair drives on the one target,
//! two [`PairSample`] → [`PairDecision`] exchanges per control period.
//!
//! The emulator runs with `-icount shift=0,sleep=off` (one instruction = 1 ns of virtual time,
//! no real-time pacing), so the target's SysTick counts instructions: [`TargetStats`] turns its
//! counters into instructions per step with the calibration loop the firmware times at boot. Every read has a deadline: a
//! missing emulator, an image that does not boot or a silent target is an [`EngineError::Pil`].

use crate::config::{ControlConfig, Precision, Test1Config};
use crate::error::{EngineError, Result};
use crate::precision::{ControlLink, init_of};
use crate::scenario::{Overrides, RunOutput};
use crate::test1::Test1Sim;
use crate::test2::{PairLink, Test2Config, Test2Sim, pair_init};
use dtc::link::{self, Decision, PairDecision, PairSample, Ready, Sample, Stats};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where the emulator and the image are, and how long to wait.
#[derive(Clone, Debug)]
pub struct PilOptions {
    /// The emulator binary. Default `qemu-system-arm` (from `$PATH`).
    pub qemu: PathBuf,
    /// The firmware ELF. Default `$EVTRACTION_FW_IMAGE`, else the release build of
    /// `scripts/fw-size.sh` (`target/fw/thumbv7em-none-eabihf/release/evtraction-fw`).
    pub image: PathBuf,
    /// Deadline for the `Ready` after start-up.
    pub boot_timeout: Duration,
    /// Deadline for each reply after a request.
    pub read_timeout: Duration,
}

impl Default for PilOptions {
    fn default() -> Self {
        let image = std::env::var_os("EVTRACTION_FW_IMAGE").map(PathBuf::from).unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../target/fw/thumbv7em-none-eabihf/release/evtraction-fw")
        });
        Self {
            qemu: PathBuf::from("qemu-system-arm"),
            image,
            boot_timeout: Duration::from_secs(20),
            read_timeout: Duration::from_secs(5),
        }
    }
}

fn pil_err(stage: &'static str, message: impl Into<String>) -> EngineError {
    EngineError::Pil { stage, message: message.into() }
}

/// The target's counters, with the derived per-step figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetStats {
    /// As sent by the target.
    pub raw: Stats,
    /// Instructions per SysTick tick, from the calibration loop (40 for a 25 MHz SysTick clock
    /// under `-icount shift=0`).
    pub insns_per_tick: f64,
}

impl TargetStats {
    /// Mean instructions per controller step (including the SysTick reads around it).
    pub fn insns_mean(&self) -> f64 {
        self.raw.ticks_total as f64 / self.raw.steps.max(1) as f64 * self.insns_per_tick
    }
    /// Fewest and most instructions of one step (resolution: one tick).
    pub fn insns_min_max(&self) -> (f64, f64) {
        (self.raw.ticks_min as f64 * self.insns_per_tick, self.raw.ticks_max as f64 * self.insns_per_tick)
    }
}

impl std::fmt::Display for TargetStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lo, hi) = self.insns_min_max();
        write!(
            f,
            "target: {} steps, {:.0} instructions/step mean ({lo:.0}..{hi:.0}; {:.1} insn/tick), peak stack {} B",
            self.raw.steps,
            self.insns_mean(),
            self.insns_per_tick,
            self.raw.stack_peak_bytes
        )
    }
}

/// The controller on QEMU.
pub struct QemuLink {
    child: Child,
    stdin: ChildStdin,
    rx: Receiver<Vec<u8>>,
    buf: VecDeque<u8>,
    read_timeout: Duration,
}

impl QemuLink {
    /// Starts the emulator on the image, sends the config's `Init` and waits for `Ready`.
    pub fn start(cfg: &Test1Config, opts: &PilOptions) -> Result<Self> {
        let mut link = Self::spawn(opts)?;
        link.handshake(&init_of(cfg).encode(), opts.boot_timeout)?;
        Ok(link)
    }

    /// Starts the emulator on the image and builds both pair drives of a Test 2 config on it
    /// (one [`link::PairInit`] and its `Ready` per inverter).
    pub fn start_pair(cfg: &Test2Config, opts: &PilOptions) -> Result<Self> {
        let mut link = Self::spawn(opts)?;
        for side in 0..2 {
            link.handshake(&pair_init(cfg, side).encode(), opts.boot_timeout)?;
        }
        Ok(link)
    }

    /// Sends an init frame and waits for the target's `Ready` of the host's protocol version.
    fn handshake(&mut self, frame: &[u8], timeout: Duration) -> Result<()> {
        self.send("booting the image", frame)?;
        let (kind, p) = self.frame("booting the image", timeout)?;
        match (kind, Ready::decode(&p)) {
            (link::KIND_READY, Some(r)) if r.version == link::VERSION => Ok(()),
            (link::KIND_READY, Some(r)) => Err(pil_err(
                "booting the image",
                format!("protocol version {} (host speaks {})", r.version, link::VERSION),
            )),
            _ => Err(pil_err("booting the image", format!("unexpected frame kind {kind} instead of Ready"))),
        }
    }

    /// Starts the emulator on the image (no frame sent yet).
    fn spawn(opts: &PilOptions) -> Result<Self> {
        if !opts.image.is_file() {
            return Err(pil_err(
                "starting the target",
                format!(
                    "firmware image {} not found (build it with scripts/fw-size.sh or set EVTRACTION_FW_IMAGE)",
                    opts.image.display()
                ),
            ));
        }
        let mut child = Command::new(&opts.qemu)
            .args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-display", "none", "-monitor", "none"])
            .args(["-serial", "stdio", "-icount", "shift=0,sleep=off", "-kernel"])
            .arg(&opts.image)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| {
                let what = if e.kind() == std::io::ErrorKind::NotFound {
                    "not found (install qemu-system-arm)".to_string()
                } else {
                    e.to_string()
                };
                pil_err("starting the target", format!("{}: {what}", opts.qemu.display()))
            })?;
        let stdin = child.stdin.take().ok_or_else(|| pil_err("starting the target", "no stdin pipe"))?;
        let mut stdout =
            child.stdout.take().ok_or_else(|| pil_err("starting the target", "no stdout pipe"))?;
        let (tx, rx) = channel();
        std::thread::spawn(move || {
            let mut b = [0u8; 4096];
            while let Ok(n @ 1..) = stdout.read(&mut b) {
                if tx.send(b[..n].to_vec()).is_err() {
                    break;
                }
            }
        });
        Ok(Self { child, stdin, rx, buf: VecDeque::new(), read_timeout: opts.read_timeout })
    }

    fn send(&mut self, stage: &'static str, b: &[u8]) -> Result<()> {
        self.stdin.write_all(b).and_then(|_| self.stdin.flush()).map_err(|e| pil_err(stage, e.to_string()))
    }

    fn byte(&mut self, stage: &'static str, deadline: Instant, timeout: Duration) -> Result<u8> {
        loop {
            if let Some(b) = self.buf.pop_front() {
                return Ok(b);
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok(chunk) => self.buf.extend(chunk),
                Err(RecvTimeoutError::Timeout) => {
                    return Err(pil_err(stage, format!("no reply within {:.1} s", timeout.as_secs_f64())));
                }
                Err(RecvTimeoutError::Disconnected) => {
                    let status = self.child.try_wait().ok().flatten();
                    return Err(pil_err(
                        stage,
                        match status {
                            Some(s) => format!("the emulator exited ({s})"),
                            None => "the emulator closed its output".to_string(),
                        },
                    ));
                }
            }
        }
    }

    /// Reads one target → host frame: its kind and payload.
    fn frame(&mut self, stage: &'static str, timeout: Duration) -> Result<(u8, Vec<u8>)> {
        let deadline = Instant::now() + timeout;
        while self.byte(stage, deadline, timeout)? != link::SYNC_TO_HOST {}
        let kind = self.byte(stage, deadline, timeout)?;
        let n =
            link::to_host_len(kind).ok_or_else(|| pil_err(stage, format!("unknown frame kind {kind}")))?;
        let p = (0..n).map(|_| self.byte(stage, deadline, timeout)).collect::<Result<Vec<u8>>>()?;
        Ok((kind, p))
    }

    /// The target's counters.
    pub fn stats(&mut self) -> Result<TargetStats> {
        const STAGE: &str = "reading the target's counters";
        self.send(STAGE, &[link::SYNC_TO_TARGET, link::KIND_STATS])?;
        let (kind, p) = self.frame(STAGE, self.read_timeout)?;
        let raw = Stats::decode(&p)
            .filter(|_| kind == link::KIND_STATS)
            .ok_or_else(|| pil_err(STAGE, format!("unexpected frame kind {kind}")))?;
        let insns_per_tick = (2 * link::CALIB_LOOPS + 1) as f64 / raw.calib_ticks.max(1) as f64;
        Ok(TargetStats { raw, insns_per_tick })
    }
}

impl QemuLink {
    /// One control step on the target: sends the sample, waits for the decision.
    pub fn step(&mut self, s: &Sample) -> Result<Decision> {
        const STAGE: &str = "waiting for a decision";
        self.send(STAGE, &s.encode())?;
        let (kind, p) = self.frame(STAGE, self.read_timeout)?;
        Decision::decode(&p)
            .filter(|_| kind == link::KIND_DECISION)
            .ok_or_else(|| pil_err(STAGE, format!("unexpected frame kind {kind}")))
    }
}

impl QemuLink {
    /// One control step of both pair drives on the target: sends both samples, then waits for
    /// both decisions (in inverter order).
    pub fn step_pair(&mut self, s: &[PairSample; 2]) -> Result<[PairDecision; 2]> {
        const STAGE: &str = "waiting for a pair decision";
        let mut bytes = [0u8; 2 * (2 + PairSample::LEN)];
        let (a, b) = bytes.split_at_mut(2 + PairSample::LEN);
        a.copy_from_slice(&s[0].encode());
        b.copy_from_slice(&s[1].encode());
        self.send(STAGE, &bytes)?;
        let mut out = [PairDecision::default(); 2];
        for (side, d) in out.iter_mut().enumerate() {
            let (kind, p) = self.frame(STAGE, self.read_timeout)?;
            *d = PairDecision::decode(&p)
                .filter(|d| kind == link::KIND_PAIR_DECISION && usize::from(d.side) == side)
                .ok_or_else(|| pil_err(STAGE, format!("unexpected frame kind {kind} for inverter {side}")))?;
        }
        Ok(out)
    }
}

impl Drop for QemuLink {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Refuses configs the firmware's fixed controller would not match: it is built for the
/// defaults of `[motor]`, `[control]` (any `controller` of `dtc`/`dtnc`, any `speed_source`) and
/// `[observer]`, θ_m0 = 0, V_dc = 400 V, and no DTNC weights file. The plant's integration
/// (`control.n_sub`, `[integrator]`) is free, as in Test 2's [`check_target_config2`].
fn check_target_config(c: &Test1Config) -> Result<()> {
    let d = Test1Config::default();
    let mut ctl = without_free_fields(&c.control, &d.control);
    ctl.controller = d.control.controller;
    let same = [
        ("motor", c.motor == d.motor),
        ("control", ctl == d.control),
        ("observer", c.observer == d.observer),
        ("inverter", c.inverter == d.inverter),
        ("scenario.theta_mech0_rad", c.scenario.theta_mech0_rad == 0.0),
    ];
    first_mismatch(
        &same,
        "the PIL firmware runs the default configuration (controller dtc or dtnc, any speed source)",
    )?;
    if c.control.controller == crate::config::ControllerKind::AnnPwm {
        return Err(crate::error::config_err("control.controller", "the PIL firmware runs dtc or dtnc"));
    }
    Ok(())
}

/// Runs Test 1 with the controller on the target: the config text and overrides as for
/// [`crate::scenario::run`]; `control.precision` is taken as f32 (what the target computes in).
/// Returns the run (digest comparable with the host f32 run) and the target's counters.
pub fn run_test1(text: &str, ov: &Overrides, opts: &PilOptions) -> Result<(RunOutput, TargetStats)> {
    let mut cfg: Test1Config = crate::config::load_toml(text, ov)?;
    cfg.control.precision = Precision::F32;
    cfg.validate()?;
    check_target_config(&cfg)?;
    let config = crate::config::to_toml(&cfg);
    let qemu = Arc::new(Mutex::new(QemuLink::start(&cfg, opts)?));
    let mut sim = Test1Sim::with_link(cfg, None, Some(Box::new(Shared(qemu.clone()))))?;
    crate::stepper::Stepper::run_to_end(&mut sim)?;
    let (m, trace) = sim.finish();
    let stats = lock(&qemu).stats()?;
    let digest = m.trace_sha256.clone();
    Ok((RunOutput::new("test1", &m, trace, digest, config), stats))
}

/// The target lent to the simulation while the caller keeps a handle for the counters.
struct Shared(Arc<Mutex<QemuLink>>);

fn lock(m: &Mutex<QemuLink>) -> std::sync::MutexGuard<'_, QemuLink> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl ControlLink for Shared {
    fn step(&mut self, s: &Sample) -> Result<Decision> {
        lock(&self.0).step(s)
    }
    fn name(&self) -> &'static str {
        "qemu"
    }
}

/// Refuses Test 2 configs the firmware's fixed pair drives would not match: the Test 2 defaults
/// of `[motor]`, `[control]` (any `speed_source` and `smc`, which the init frame carries),
/// `[observer]`, `[inverter]` and the master-selection fields of `[scenario]`. The vehicle, the
/// variant, the timeline, the windows, the initial master, the flying start and the plant's
/// integration (`control.n_sub`, `[integrator]`) are free.
fn check_target_config2(c: &Test2Config) -> Result<()> {
    if c.inverter.dc_link.is_some() {
        return Err(crate::error::config_err(
            "inverter.dc_link",
            "the PIL pair sample frame carries no DC-link voltage: leave the DC link out with the target",
        ));
    }
    let d = Test2Config::default();
    let mut ctl = without_free_fields(&c.control, &d.control);
    ctl.smc = d.control.smc;
    let (s, ds) = (&c.scenario, &d.scenario);
    let same = [
        ("motor", c.motor == d.motor),
        ("control", ctl == d.control),
        ("observer", c.observer == d.observer),
        ("inverter", c.inverter == d.inverter),
        ("scenario.master_selection", s.master_selection == ds.master_selection),
        ("scenario.master_hysteresis_deg", s.master_hysteresis_deg == ds.master_hysteresis_deg),
        ("scenario.master_filter_tau_s", s.master_filter_tau_s == ds.master_filter_tau_s),
        ("scenario.master_dwell_s", s.master_dwell_s == ds.master_dwell_s),
        (
            "scenario.master_speed_hysteresis_rad_s",
            s.master_speed_hysteresis_rad_s == ds.master_speed_hysteresis_rad_s,
        ),
        (
            "scenario.master_torque_hysteresis_nm",
            s.master_torque_hysteresis_nm == ds.master_torque_hysteresis_nm,
        ),
    ];
    first_mismatch(
        &same,
        "the PIL firmware runs Test 2's default pair drives (any speed source, SMC tuning, variant and vehicle)",
    )
}

/// `[control]` `c` with the fields that no PIL firmware fixes set to the defaults `d`: the speed
/// source, the precision (f32 on the target) and the plant's sub-steps `n_sub` (not the
/// controller's).
fn without_free_fields(c: &ControlConfig, d: &ControlConfig) -> ControlConfig {
    let mut ctl = *c;
    ctl.speed_source = d.speed_source;
    ctl.precision = d.precision;
    ctl.n_sub = d.n_sub;
    ctl
}

/// The firmware checks of [`check_target_config`] and [`check_target_config2`]: `same` lists
/// (config field, whether it matches what the firmware is built for) in the order reported; the
/// first mismatch is a config error on that field saying what the firmware runs (`runs`).
fn first_mismatch(same: &[(&str, bool)], runs: &str) -> Result<()> {
    match same.iter().find(|(_, ok)| !ok) {
        Some((field, _)) => Err(crate::error::config_err(field, runs)),
        None => Ok(()),
    }
}

/// Runs Test 2 with both inverters' pair drives on the target: the config text and overrides as
/// for [`crate::scenario::run`]; `control.precision` is taken as f32. Returns the run (digest
/// comparable with the host f32 run) and the target's counters (per pair step).
pub fn run_test2(text: &str, ov: &Overrides, opts: &PilOptions) -> Result<(RunOutput, TargetStats)> {
    let mut cfg = crate::test2::load_config(text, ov)?;
    cfg.control.precision = Precision::F32;
    cfg.validate()?;
    check_target_config2(&cfg)?;
    let config = crate::config::to_toml(&cfg);
    let qemu = Arc::new(Mutex::new(QemuLink::start_pair(&cfg, opts)?));
    let mut sim = Test2Sim::with_link(cfg, Some(Box::new(Shared(qemu.clone()))))?;
    crate::stepper::Stepper::run_to_end(&mut sim)?;
    let (m, trace) = sim.finish();
    let stats = lock(&qemu).stats()?;
    let digest = m.trace_sha256.clone();
    Ok((RunOutput::new("test2", &m, trace, digest, config), stats))
}

impl PairLink for Shared {
    fn step(&mut self, s: &[PairSample; 2]) -> Result<[dtc::pair::PairOutput<f64>; 2]> {
        Ok(lock(&self.0).step_pair(s)?.map(|d| d.output()))
    }
    fn name(&self) -> &'static str {
        "qemu"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both tests' target checks compare the controller's fields only: the plant's sub-steps
    /// (`control.n_sub`, `[integrator]`) are free, a controller field is named.
    #[test]
    fn target_checks_leave_the_plant_integration_free() {
        let mut c1 = Test1Config::default();
        let mut c2 = Test2Config::default();
        (c1.control.n_sub, c2.control.n_sub) = (8, 8);
        c1.integrator.n_sub = 2;
        c2.integrator.n_sub = 3;
        c1.integrator.scheme = crate::integrator::Scheme::Reference;
        assert!(check_target_config(&c1).is_ok());
        assert!(check_target_config2(&c2).is_ok());
        let mut linked = c2;
        linked.inverter.dc_link = Some(pmsm::DcLinkParams::default());
        assert_eq!(check_target_config2(&linked).unwrap_err().field(), Some("inverter.dc_link"));
        (c1.control.flux_band_wb, c2.control.flux_band_wb) = (0.003, 0.003);
        assert_eq!(check_target_config(&c1).unwrap_err().field(), Some("control"));
        assert_eq!(check_target_config2(&c2).unwrap_err().field(), Some("control"));
    }
}
