//! Shared harness: vehicle-only runs with an ideal speed-tracking torque law (spec vehicle §7).

use std::sync::OnceLock;
use vehicle::{Diagnostics, Inputs, Params, Scenario, State, rhs, rk4_step, side_refs};

/// Vehicle-only step (spec vehicle §7): h = 1e-4 s.
pub const H: f64 = 1e-4;
/// Step length in ns.
pub const H_NS: u64 = 100_000;

/// Ideal speed-tracking torque law: a discrete PI per wheel on Ω* − Ω, clamped at ±T_max with
/// conditional integration. Sampled at the start of each step, held over it (spec vehicle §7).
/// With the same reference on both wheels of a side its steady state is the shared-inverter
/// "sides locked" state of §5.3/§6.5 (both wheels at exactly one speed); transients differ.
#[derive(Clone, Copy, Debug)]
pub struct SpeedPi {
    pub kp: f64,
    pub ki: f64,
    pub tmax: f64,
    pub integ: [f64; 4],
}

impl SpeedPi {
    pub fn new(p: &Params) -> Self {
        Self { kp: 2000.0, ki: 50_000.0, tmax: p.motor_torque_max_nm, integ: [0.0; 4] }
    }

    pub fn torque(&mut self, refs: [f64; 4], speed: [f64; 4], h: f64) -> [f64; 4] {
        core::array::from_fn(|i| {
            let e = refs[i] - speed[i];
            let u = self.kp * e + self.integ[i];
            let sat = u.clamp(-self.tmax, self.tmax);
            // Conditional integration: do not wind up further into the limit.
            if sat == u || (u > self.tmax && e < 0.0) || (u < -self.tmax && e > 0.0) {
                self.integ[i] += self.ki * e * h;
            }
            sat
        })
    }
}

/// One logged sample (every 1 ms).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t: f64,
    pub delta: f64,
    pub s: State,
    pub d: Diagnostics,
    pub torque: [f64; 4],
    pub refs: [f64; 4],
}

/// A recorded run.
pub struct Run {
    pub p: Params,
    pub samples: Vec<Sample>,
    pub start: State,
    pub end: State,
    /// max over every step of |ΣF_z − M g cos θ| / (M g cos θ).
    pub max_fz_sum_rel_err: f64,
}

impl Run {
    /// Samples with t in [t0, t1].
    pub fn window(&self, t0: f64, t1: f64) -> impl Iterator<Item = &Sample> {
        self.samples.iter().filter(move |x| x.t >= t0 - 1e-9 && x.t <= t1 + 1e-9)
    }

    /// The sample at time t (1 ms grid).
    pub fn at(&self, t: f64) -> &Sample {
        &self.samples[(t * 1000.0).round() as usize]
    }
}

/// Runs `sc` vehicle-only for `duration` s with the PI law on the ED's per-side references.
pub fn run_scenario(p: &Params, sc: &Scenario, duration: f64) -> Run {
    let mut s = sc.initial_state(p);
    let start = s;
    let mut pi = SpeedPi::new(p);
    if sc.initial_speed_mps != 0.0 {
        pi.integ = vehicle::resistance::steady_wheel_torques(p, sc.initial_speed_mps);
    }
    let n = (duration / H).round() as u64;
    let mut samples = Vec::with_capacity((duration * 1000.0) as usize + 1);
    let mg = p.mass_kg * p.gravity_mps2 * numerics::gateway::cos(p.grade_rad);
    let mut max_fz = 0.0f64;
    for k in 0..=n {
        let delta = sc.steering(k, H_NS);
        let refs = side_refs(p, sc.speed_ref(k, H_NS), delta, sc.ed_mode).per_wheel();
        let torque = pi.torque(refs, s.wheel_speed, H);
        let inp = Inputs::from_steering(p, delta, torque);
        let (_, d) = rhs(p, &s, &inp);
        let fz = d.fz_n;
        max_fz = max_fz.max(((fz[0] + fz[2]) + (fz[1] + fz[3]) - mg).abs() / mg);
        assert!(s.vx.is_finite() && s.r.is_finite(), "non-finite state at step {k}");
        if k % 10 == 0 {
            samples.push(Sample { t: k as f64 * H, delta, s, d, torque, refs });
        }
        if k < n {
            s = rk4_step(p, &s, &inp, H);
        }
    }
    Run { p: *p, samples, start, end: s, max_fz_sum_rel_err: max_fz }
}

/// Test 2 (`test2.paper`) vehicle-only, 24 s, shared by several tests.
pub fn paper_run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run_scenario(&Params::paper(), &Scenario::paper(), 24.0))
}

/// Test 2-HS (`test2.hs`) vehicle-only, through the first hold and its ramp back (13.0 s).
pub fn hs_run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run_scenario(&Params::paper(), &Scenario::hs(), 13.0))
}

/// Mean of `f` over samples in [t0, t1].
pub fn mean(run: &Run, t0: f64, t1: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let (mut acc, mut n) = (0.0, 0);
    for x in run.window(t0, t1) {
        acc += f(x);
        n += 1;
    }
    acc / n as f64
}

/// `|a/b − 1| <= tol`.
pub fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    ((a / b) - 1.0).abs() <= tol
}
