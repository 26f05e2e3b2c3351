//! Test 2's DC links (`[inverter.dc_link]`, off by default; `pmsm::dc_link`): one battery of EMF
//! E_b and internal resistance R_b and one capacitor C per inverter, shared by that inverter's two
//! machines (spec vehicle §6 shared inverter, motor-control §2.1); both inverters get the same
//! parameters and independent states.
//!
//! Per inverter x ∈ {A, B}: i_b = (E_b − v_dc)/R_b, C dv_dc/dt = i_b − i_dc with
//! i_dc = Σ_legs S (i_x,1 + i_x,2); both machines' stator voltages are S·v_dc of the stage. The
//! links are integrated with the machines in both schemes ([`super::coupled`]'s linked state in
//! `reference`, [`super::multirate`]'s per-inverter sub-steps in `fast`); v_dc(0) = E_b. The drives
//! sample v_dc at every control instant ([`super::drives`]).
//!
//! Step: the link's time constant R_b C (50 µs by default) is shorter than the control period, so
//! with the link each plant sub-step of h is split into the fewest equal RK4 steps of at most
//! R_b C/10 ([`DcLinks::steps`]; the default link: `reference`'s 5 µs stays whole, `fast`'s 10 µs
//! is halved), which keeps the link's energy residual below 10⁻⁶ (`tests/test2_dc_link.rs`).
//!
//! Energy per inverter: ∫E_b i_b = ∫R_b i_b² + Δ(½Cv_dc²) + ∫v_dc i_dc, and ∫v_dc i_dc equals the
//! two machines' electrical input Σ∫(3/2)v·i dt (ideal switches: v_dc S·i_abc = (3/2)v_αβ·i_αβ).
//! The window metrics (mean v_dc, ī_dc, the sag E_b − v̄_dc against R_b ī_dc, the ripple) are taken
//! on the control grid: the v_dc the controllers sample.

use super::config::Test2Scenario;
use super::drives::DcSample;
use super::metrics::reached;
use crate::dc_link::{DcWindowAcc, DcWindowMetrics, LinkState};
use pmsm::{DcLinkParams, DcMeasurement};
use serde::Serialize;

/// The DC links of a running Test 2 (plain data, cloned with the simulation).
#[derive(Clone, Copy, Debug)]
pub(super) struct DcLinks {
    /// Parameters (both inverters).
    pub params: DcLinkParams,
    /// RK4 steps per control period and their length [s] with the link ([`Self::steps`]).
    pub steps: (u32, f64),
    /// States of inverters A and B.
    pub link: [LinkState; 2],
    /// ∫v_dc dt of A and B at the last control instant [V·s] (the period means).
    v_integral_prev: [f64; 2],
    /// Control period [s].
    ts: f64,
    /// Straight window, right turn, left turn [s].
    windows: [[f64; 2]; 3],
    t_end: f64,
    /// The whole run, per inverter.
    run: [DcWindowAcc; 2],
    /// The windows of `windows`, per inverter.
    win: [[DcWindowAcc; 3]; 2],
}

impl DcLinks {
    /// Both links at t = 0 (v_dc = E_b) with the windows of `s`, for a control period `ts` [s] of
    /// `n_sub` plant sub-steps.
    pub fn new(params: DcLinkParams, s: &Test2Scenario, ts: f64, n_sub: u32) -> Self {
        let link = LinkState::new(&params);
        let mut d = Self {
            params,
            steps: Self::steps(&params, ts, n_sub),
            link: [link; 2],
            v_integral_prev: [0.0; 2],
            ts,
            windows: [s.straight_window_s, s.turn_windows_s[0], s.turn_windows_s[1]],
            t_end: s.t_end_s,
            run: [DcWindowAcc::default(); 2],
            win: [[DcWindowAcc::default(); 3]; 2],
        };
        d.push(0.0);
        d
    }

    /// The RK4 steps per control period of `ts` [s] and their length [s]: each of the `n_sub`
    /// sub-steps split into the fewest equal steps of at most R_b C/10 (a relative 10⁻⁹ of slack,
    /// so that a sub-step of exactly R_b C/10 stays whole).
    pub fn steps(p: &DcLinkParams, ts: f64, n_sub: u32) -> (u32, f64) {
        let h_max = 0.1 * p.battery_resistance_ohm * p.capacitance_f;
        let h = ts / n_sub as f64;
        let split = ((h / h_max) * (1.0 - 1e-9)).ceil().clamp(1.0, 1e6) as u32;
        let n = n_sub * split;
        (n, ts / n as f64)
    }

    /// The link voltages of A and B now [V].
    #[inline]
    pub fn v_dc(&self) -> [f64; 2] {
        [self.link[0].v_dc, self.link[1].v_dc]
    }

    /// What the drives measure at control instant `k` (`measurement`): v_dc(t_k), and with
    /// `"period_mean"` or `"auto"` (from k = 1 on) the mean over [t_{k−1}, t_k] from ∫v_dc dt.
    pub fn sample(&self, k: u64) -> DcSample {
        let mean = |s: usize| (self.link[s].v_integral - self.v_integral_prev[s]) / self.ts;
        let mean_prev =
            (self.params.measurement != DcMeasurement::Sample && k > 0).then(|| [mean(0), mean(1)]);
        DcSample { now: self.v_dc(), mean_prev }
    }

    /// Adds the link states at control instant `t` [s] to the run and the windows holding it;
    /// `prev` are the states at the previous control instant.
    pub fn push_period(&mut self, t: f64, prev: &[LinkState; 2]) {
        self.v_integral_prev = [prev[0].v_integral, prev[1].v_integral];
        self.push(t);
    }

    /// Adds the link states at control instant `t` [s] to the run and the windows holding it.
    fn push(&mut self, t: f64) {
        for side in 0..2 {
            self.run[side].push(t, &self.link[side]);
            for (w, acc) in self.windows.iter().zip(self.win[side].iter_mut()) {
                if t >= w[0] && t < w[1] {
                    acc.push(t, &self.link[side]);
                }
            }
        }
    }

    /// Metrics of inverter `side` with its two machines' electrical input `machines_j` [J] since
    /// t = 0.
    pub fn summary(&self, side: usize, machines_j: f64) -> InverterDcLink {
        let p = &self.params;
        let l = &self.link[side];
        let win = |n: usize| {
            if reached(self.windows[n][1], self.t_end) { self.win[side][n].summary(p) } else { None }
        };
        let (res, cap) = l.residual_j(p);
        InverterDcLink {
            battery_emf_v: p.battery_emf_v,
            battery_resistance_ohm: p.battery_resistance_ohm,
            capacitance_f: p.capacitance_f,
            run: self.run[side].summary(p),
            straight: win(0),
            turns: [win(1), win(2)],
            energy: LinkEnergy {
                battery_j: l.battery_j,
                battery_loss_j: l.battery_loss_j,
                capacitor_delta_j: cap,
                inverter_j: l.inverter_j,
                machines_j,
                residual_relative: res / l.battery_j,
                inverter_machines_relative: (l.inverter_j - machines_j) / l.battery_j,
            },
        }
    }
}

/// The energy balance of one inverter's link since t = 0 [J].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct LinkEnergy {
    /// ∫E_b i_b dt.
    pub battery_j: f64,
    /// ∫R_b i_b² dt.
    pub battery_loss_j: f64,
    /// ½C v_dc(T)² − ½C v_dc(0)².
    pub capacitor_delta_j: f64,
    /// ∫v_dc i_dc dt.
    pub inverter_j: f64,
    /// Σ∫(3/2)v·i dt of the inverter's two machines.
    pub machines_j: f64,
    /// (battery − loss − Δcapacitor − inverter)/battery [–].
    pub residual_relative: f64,
    /// (inverter − machines)/battery [–].
    pub inverter_machines_relative: f64,
}

/// `dc_link` entry of an inverter in Test 2's `metrics.json` (with `[inverter.dc_link]` only).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct InverterDcLink {
    /// E_b [V].
    pub battery_emf_v: f64,
    /// R_b [Ω].
    pub battery_resistance_ohm: f64,
    /// C [F].
    pub capacitance_f: f64,
    /// The whole run (control grid).
    pub run: Option<DcWindowMetrics>,
    /// Straight window; `null` when the run ends before it does.
    pub straight: Option<DcWindowMetrics>,
    /// Right turn, then left turn; each `null` when the run ends before it does.
    pub turns: [Option<DcWindowMetrics>; 2],
    /// Energy balance since t = 0.
    pub energy: LinkEnergy,
}
