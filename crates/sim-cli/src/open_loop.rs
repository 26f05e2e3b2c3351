//! Open-loop plant validation: fixed mechanical speed, constant dq voltage, from zero current
//! (spec motor-control §1.1; compare with lab data or `../reference/pmsm_dq_step.csv`).

use crate::config::MotorConfig;
use crate::config::positive;
use crate::error::{EngineError, Result, config_err};
use pmsm::{Dq, Machine, Magnetics, MechParams};
use serde::{Deserialize, Serialize};

/// Open-loop run settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OpenLoopConfig {
    /// Motor (its `model = "flux_map"` integrates the flux map's plant).
    pub motor: MotorConfig,
    /// Fixed mechanical speed Ω [rad/s]. Default 200.
    pub speed_mech_rad_s: f64,
    /// d voltage [V]. Default −20.
    pub vd_v: f64,
    /// q voltage [V]. Default 80.
    pub vq_v: f64,
    /// Duration [s]. Default 5e-3.
    pub t_end_s: f64,
    /// Output row interval [s]. Default 50e-6.
    pub dt_s: f64,
    /// Plant integration step h [s] (the plant's own; rows need not be multiples). Default 5e-6.
    pub h_s: f64,
    /// Integration scheme ([`crate::integrator`]). `reference` integrates with steps ≤ `h_s`;
    /// `fast` with steps ≤ [`FAST_PERIOD_S`] / `integrator.n_sub` (the `fast` scheme's sub-step at
    /// the 20 µs control period: 5 µs by default, 10 µs with Test 2's `n_sub = 2`). The voltage
    /// is constant in the rotor frame, so there is no rotation to take by angle addition.
    pub integrator: crate::integrator::IntegratorConfig,
}

impl Default for OpenLoopConfig {
    fn default() -> Self {
        Self {
            motor: MotorConfig::default(),
            speed_mech_rad_s: 200.0,
            vd_v: -20.0,
            vq_v: 80.0,
            t_end_s: 5e-3,
            dt_s: 50e-6,
            h_s: 5e-6,
            integrator: crate::integrator::IntegratorConfig::default(),
        }
    }
}

/// Largest |Ω| an open-loop run accepts [rad/s] (≈ 95 000 rpm; the RK4 step stays stable).
pub const MAX_SPEED_MECH_RAD_S: f64 = 1e4;
/// Largest |v_d|, |v_q| an open-loop run accepts [V].
pub const MAX_VOLTAGE_V: f64 = 1e4;

/// The trace signals of an open-loop run (the columns of its rows).
pub const SIGNALS: [crate::trace::Signal; 4] = [
    crate::trace::sig("t_s", "s", "/motor"),
    crate::trace::sig("id_a", "A", "/motor"),
    crate::trace::sig("iq_a", "A", "/motor"),
    crate::trace::sig("torque_nm", "N*m", "/motor"),
];
/// Control period whose `integrator.n_sub`-th part bounds the `fast` scheme's open-loop step [s].
pub const FAST_PERIOD_S: f64 = 20e-6;

/// Rows (t [s], i_d [A], i_q [A], T_e [N·m]).
pub type OpenLoopRows = Vec<[f64; 4]>;

/// What an open-loop run reports (its `metrics.json`).
#[derive(Clone, Debug, Serialize)]
pub struct OpenLoopMetrics {
    /// `"open-loop"`.
    pub scenario: &'static str,
    /// Rows sampled.
    pub rows: usize,
    /// sha256 of the trace.
    pub trace_sha256: String,
}

impl OpenLoopConfig {
    /// Validates, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.motor.validate()?;
        crate::config::finite("speed_mech_rad_s", self.speed_mech_rad_s)?;
        crate::config::finite("vd_v", self.vd_v)?;
        crate::config::finite("vq_v", self.vq_v)?;
        positive("t_end_s", self.t_end_s)?;
        positive("dt_s", self.dt_s)?;
        positive("h_s", self.h_s)?;
        if self.speed_mech_rad_s.abs() > MAX_SPEED_MECH_RAD_S {
            return Err(config_err(
                "speed_mech_rad_s",
                format!(
                    "must be in [-{MAX_SPEED_MECH_RAD_S}, {MAX_SPEED_MECH_RAD_S}] rad/s (got {})",
                    self.speed_mech_rad_s
                ),
            ));
        }
        for (name, v) in [("vd_v", self.vd_v), ("vq_v", self.vq_v)] {
            if v.abs() > MAX_VOLTAGE_V {
                return Err(config_err(
                    name,
                    format!("must be in [-{MAX_VOLTAGE_V}, {MAX_VOLTAGE_V}] V (got {v})"),
                ));
            }
        }

        self.integrator.validate_fields()?;
        if self.t_end_s / self.dt_s > 1e7 {
            return Err(config_err("dt_s", "more than 1e7 output rows"));
        }
        Ok(())
    }
}

/// Integrates the flux-state dq model (RK4, or RK6 with `integrator.method = "rk6"`, step ≤ h)
/// and samples every `dt_s`.
pub fn run(cfg: &OpenLoopConfig) -> Result<OpenLoopRows> {
    cfg.validate()?;
    let m = Machine::new(cfg.motor.params, MechParams::default())?;
    match cfg.motor.load_flux_map()? {
        Some((map, _)) => integrate(&m.with_magnetics(&map), cfg),
        None => integrate(&m, cfg),
    }
}

/// [`run`] with the magnetic model of `m`.
fn integrate<M: Magnetics>(m: &Machine<M>, cfg: &OpenLoopConfig) -> Result<OpenLoopRows> {
    let w_e = cfg.motor.p() * cfg.speed_mech_rad_s;
    let v = Dq::new(cfg.vd_v, cfg.vq_v);
    let n_rows = (cfg.t_end_s / cfg.dt_s + 1e-9) as u64 + 1;
    let h_max = match cfg.integrator.scheme {
        crate::integrator::Scheme::Reference => cfg.h_s,
        crate::integrator::Scheme::Fast => FAST_PERIOD_S / cfg.integrator.n_sub as f64,
    };
    let sub = ((cfg.dt_s / h_max) - 1e-9).ceil().max(1.0) as u64;
    let h = cfg.dt_s / sub as f64;
    let method = cfg.integrator.method_in_force().rk();
    let mut psi = m.flux_dq(Dq::new(0.0, 0.0));
    let mut rows = Vec::with_capacity(n_rows as usize);
    let i_limit = 20.0 * cfg.motor.i_max_a;
    for r in 0..n_rows {
        let i = m.current_dq(psi);
        let bad = if !(psi.d.is_finite() && psi.q.is_finite()) {
            Some("non-finite flux linkage".to_string())
        } else if i.norm() > i_limit {
            Some(format!("stator current {:.1} A exceeds 20 x i_max_a", i.norm()))
        } else {
            None
        };
        if let Some(detail) = bad {
            return Err(EngineError::Diverged { t_s: r as f64 * cfg.dt_s, step: r * sub, detail });
        }
        rows.push([r as f64 * cfg.dt_s, i.d, i.q, m.torque(psi)]);
        for j in 0..sub {
            let t0 = (r * sub + j) as f64 * h;
            psi = method.step(&psi, t0, h, |_, p| m.flux_derivative(*p, v, w_e));
        }
    }
    Ok(rows)
}
