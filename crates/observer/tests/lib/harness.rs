//! A true IPMSM at (practically) fixed speed, fed with a realistic voltage, and the bookkeeping of
//! the observer errors of spec §8.2.

use observer::{Mras, MrasEstimate};
use pmsm::frames::inv_park;
use pmsm::math::wrap_pi;
use pmsm::{AlphaBeta, Dq, Machine, MachineState, MechParams, MotorParams, Real, rk4_step};

/// Control period [s] (spec §3.6) and RK4 sub-steps (spec §1.4).
pub const TS: f64 = 20e-6;
pub const N_SUB: usize = 4;

/// The true machine: Table 1 with a huge inertia, so Ω stays at its initial value.
pub struct Rig {
    pub machine: Machine,
    pub x: MachineState,
    /// Constant rotor-frame voltage [V], rotated to αβ with the true mid-interval angle.
    pub v_dq: Dq<f64>,
    /// Voltage applied over the last interval [k−1, k] [V].
    pub v_prev: AlphaBeta<f64>,
}

/// Steady-state voltage for current `i` at electrical speed `w` (spec §1.1 with di/dt = 0).
pub fn steady_voltage(m: &MotorParams, i: Dq<f64>, w: f64) -> Dq<f64> {
    Dq::new(m.rs_ohm * i.d - w * m.lq_h * i.q, m.rs_ohm * i.q + w * (m.ld_h * i.d + m.flux_pm_wb))
}

impl Rig {
    /// At `speed_mech` [rad/s], rotor angle `theta_mech` [rad], already in the steady state of
    /// current `i` [A] (or at zero current with `start_at_zero_current`).
    pub fn new(speed_mech: f64, theta_mech: f64, i: Dq<f64>, start_at_zero_current: bool) -> Self {
        let machine =
            Machine::new(MotorParams::default(), MechParams { inertia_kgm2: 1e12, friction_nms: 0.0 })
                .unwrap();
        let v_dq = steady_voltage(&machine.motor, i, machine.motor.p() * speed_mech);
        let psi = if start_at_zero_current { machine.flux_dq(Dq::new(0.0, 0.0)) } else { machine.flux_dq(i) };
        let x = MachineState { psi, speed_mech, theta_mech };
        // Before k = 0 the same voltage was applied (or none, from zero current).
        let mut rig = Self { machine, x, v_dq, v_prev: AlphaBeta::ZERO };
        if !start_at_zero_current {
            rig.v_prev = rig.voltage_for_interval_ending_now();
        }
        rig
    }

    fn true_theta_elec(&self) -> f64 {
        self.machine.outputs(&self.x).theta_elec
    }

    fn voltage_for_interval_ending_now(&self) -> AlphaBeta<f64> {
        let w = self.machine.motor.p() * self.x.speed_mech;
        inv_park(self.v_dq, self.true_theta_elec() - 0.5 * w * TS)
    }

    /// One control period: sample, call `observe(i_ab(k), v_ab over [k−1,k])`, apply the voltage
    /// over [k, k+1], integrate the plant. Returns (estimate, true θ_e(k), true Ω(k)).
    pub fn step<E>(&mut self, observe: impl FnOnce(AlphaBeta<f64>, AlphaBeta<f64>) -> E) -> (E, f64, f64) {
        let o = self.machine.outputs(&self.x);
        let est = observe(o.i_ab, self.v_prev);
        let w = self.machine.motor.p() * self.x.speed_mech;
        let v = inv_park(self.v_dq, o.theta_elec + 0.5 * w * TS);
        let h = TS / N_SUB as f64;
        let m = self.machine;
        for _ in 0..N_SUB {
            self.x = rk4_step(&self.x, 0.0, h, |_, s| m.derivative(s, v, 0.0));
        }
        self.v_prev = v;
        (est, o.theta_elec, o.speed_mech)
    }
}

/// Errors of spec §8.2 at control instants: e_Ω = Ω̂ − Ω, e_θ = wrap(θ̂_e − θ_e).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    pub speed_err: Vec<f64>,
    pub angle_err: Vec<f64>,
}

impl Trace {
    pub fn push(&mut self, speed_mech_est: f64, theta_est: f64, speed_mech: f64, theta: f64) {
        self.speed_err.push(speed_mech_est - speed_mech);
        self.angle_err.push(wrap_pi(theta_est - theta));
    }

    /// Earliest time [s] after which |e_Ω| ≤ `tol_speed` and |e_θ| ≤ `tol_angle` hold to the end;
    /// None if they do not hold at the end.
    pub fn settling_s(&self, tol_speed: f64, tol_angle: f64) -> Option<f64> {
        let n = self.speed_err.len();
        let bad = |k: usize| self.speed_err[k].abs() > tol_speed || self.angle_err[k].abs() > tol_angle;
        if n == 0 || bad(n - 1) {
            return None;
        }
        let last_bad = (0..n).rev().find(|&k| bad(k));
        Some(last_bad.map_or(0.0, |k| (k + 1) as f64 * TS))
    }

    /// (mean, max |·|) of a signal over the samples [from, len).
    pub fn stats(v: &[f64], from: usize) -> (f64, f64) {
        let w = &v[from..];
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        let max = w.iter().fold(0.0_f64, |m, x| m.max(Real::abs(*x)));
        (mean, max)
    }
}

/// Runs `steps` periods of a fresh rig with an f64 observer; returns the trace and the last estimate.
pub fn run_f64(
    mras: &mut Mras<f64>,
    speed_mech: f64,
    i: Dq<f64>,
    start_at_zero_current: bool,
    steps: usize,
) -> (Trace, MrasEstimate<f64>) {
    let mut rig = Rig::new(speed_mech, 0.0, i, start_at_zero_current);
    let mut tr = Trace::default();
    let mut last = MrasEstimate::default();
    for _ in 0..steps {
        let (e, th, sp) = rig.step(|i_ab, v_ab| mras.update(i_ab, v_ab));
        tr.push(e.speed_mech, e.theta_elec, sp, th);
        last = e;
    }
    (tr, last)
}
