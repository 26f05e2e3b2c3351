//! The DC link of `[inverter.dc_link]` (`pmsm::dc_link`): the link's own state [`LinkState`]
//! (v_dc and its energy and charge integrals) and window metrics [`DcWindowAcc`] (mean sag against
//! R_b ī_dc, ripple), shared with Test 2's per-inverter links (`crate::test2`); and Test 1's
//! joint state: the machine and the link capacitor integrated as one state, so the inverter
//! voltage S·v_dc follows v_dc inside every RK4 stage.
//!
//! Joint state (ψ_dq, Ω, θ_m, v_dc) with v_αβ = S·v_dc (spec §2.1), i_dc = Σ S_x i_x,
//! C dv_dc/dt = (E_b − v_dc)/R_b − i_dc. Energy: ∫E_b i_b = ∫R_b i_b² + Δ(½Cv_dc²) + ΔW_mag +
//! ∫(3/2)R_s|i|² + ∫T_e Ω, since v_dc i_dc = (3/2) v_αβ·i_αβ for ideal switches.

use crate::metrics::Stats;
use pmsm::{DcLinkParams, Machine, MachineState, OdeState, PwmDuties, Real, SwitchState, rk4_step};
use serde::Serialize;

/// The link's own state: the capacitor voltage and the link's energy and charge integrals since
/// t = 0 (shared by Test 1's joint state and each inverter of Test 2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkState {
    /// DC-link (capacitor) voltage v_dc [V].
    pub v_dc: f64,
    /// ∫E_b i_b dt: energy from the battery EMF [J].
    pub battery_j: f64,
    /// ∫R_b i_b² dt: battery resistance loss [J].
    pub battery_loss_j: f64,
    /// ∫v_dc i_dc dt: energy into the inverter [J].
    pub inverter_j: f64,
    /// ∫i_dc dt [C].
    pub charge_c: f64,
    /// ∫v_dc dt [V·s].
    pub v_integral: f64,
}

impl LinkState {
    /// At t = 0: v_dc = E_b, every integral 0.
    pub fn new(p: &DcLinkParams) -> Self {
        Self { v_dc: p.initial_voltage(), ..Self::default() }
    }

    /// d/dt of the link state for the inverter's input current `i_dc` [A]:
    /// C dv_dc/dt = i_b − i_dc, the integrands E_b i_b, R_b i_b², v_dc i_dc, i_dc, v_dc.
    #[inline]
    pub fn derivative(&self, p: &DcLinkParams, i_dc: f64) -> Self {
        let ib = p.battery_current(self.v_dc);
        Self {
            v_dc: p.voltage_derivative(self.v_dc, i_dc),
            battery_j: p.battery_emf_v * ib,
            battery_loss_j: p.battery_resistance_ohm * ib * ib,
            inverter_j: self.v_dc * i_dc,
            charge_c: i_dc,
            v_integral: self.v_dc,
        }
    }

    /// Energy balance of the link since t = 0 [J]: E_b∫i_b − R_b∫i_b² − Δ(½Cv_dc²) − ∫v_dc i_dc
    /// (zero up to the integration error), and the capacitor term Δ(½Cv_dc²).
    pub fn residual_j(&self, p: &DcLinkParams) -> (f64, f64) {
        let cap = p.capacitor_energy_j(self.v_dc) - p.capacitor_energy_j(p.initial_voltage());
        (self.battery_j - self.battery_loss_j - cap - self.inverter_j, cap)
    }
}

impl OdeState for LinkState {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            v_dc: self.v_dc + k * d.v_dc,
            battery_j: self.battery_j + k * d.battery_j,
            battery_loss_j: self.battery_loss_j + k * d.battery_loss_j,
            inverter_j: self.inverter_j + k * d.inverter_j,
            charge_c: self.charge_c + k * d.charge_c,
            v_integral: self.v_integral + k * d.v_integral,
        }
    }
}

/// The joint state of Test 1 and its energy and charge integrals since t = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkedState {
    /// Machine state.
    pub x: MachineState,
    /// The link: v_dc and its integrals.
    pub link: LinkState,
    /// ∫(3/2) R_s |i_dq|² dt: copper loss [J].
    pub copper_j: f64,
    /// ∫T_e Ω dt: air-gap mechanical energy [J].
    pub mech_j: f64,
}

impl OdeState for LinkedState {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            x: self.x.axpy(k, &d.x),
            link: self.link.axpy(k, &d.link),
            copper_j: self.copper_j + k * d.copper_j,
            mech_j: self.mech_j + k * d.mech_j,
        }
    }
}

/// d/dt of [`LinkedState`] with the legs at `sw` and load torque `load` [N·m] (module docs); the
/// stage's own θ_e rotates the currents and the voltage.
#[inline]
pub fn derivative(m: &Machine, p: &DcLinkParams, s: &LinkedState, sw: SwitchState, load: f64) -> LinkedState {
    let (sn, cs) = Real::sin_cos(m.motor.p() * s.x.theta_mech);
    let i = m.current_dq(s.x.psi);
    let i_dc = sw.dc_current(i.to_alpha_beta(sn, cs).to_abc());
    LinkedState {
        x: m.derivative_at_angle(&s.x, sw.voltage(s.link.v_dc), (sn, cs), load),
        link: s.link.derivative(p, i_dc),
        copper_j: m.copper_loss_w(i),
        mech_j: m.torque_at(s.x.psi, i) * s.x.speed_mech,
    }
}

/// One plant sub-step [τ₀, τ₀ + h] of a period (τ [s] since its start, T_s = `ts`): the held state
/// `held`, or the centre-aligned PWM `duties` cut at their switching instants (spec §7.4(3)).
#[allow(clippy::too_many_arguments)]
pub fn substep(
    m: &Machine,
    p: &DcLinkParams,
    s: &LinkedState,
    held: SwitchState,
    duties: Option<PwmDuties>,
    tau0: f64,
    h: f64,
    ts: f64,
    load: f64,
) -> LinkedState {
    match duties {
        None => rk4_step(s, 0.0, h, |_, y| derivative(m, p, y, held, load)),
        Some(d) => {
            let mut y = *s;
            for seg in d.segments(ts, tau0, h) {
                y = rk4_step(&y, seg.start, seg.len, |_, z| derivative(m, p, z, seg.state, load));
            }
            y
        }
    }
}

/// DC-link accumulators of one window (sub-step grid).
#[derive(Clone, Copy, Debug, Default)]
pub struct DcWindowAcc {
    v: Stats,
    first: Option<(f64, LinkState)>,
    last: Option<(f64, LinkState)>,
}

impl DcWindowAcc {
    /// Adds the link state at `t` [s] (a sub-step end in Test 1, a control instant in Test 2).
    pub fn push(&mut self, t: f64, s: &LinkState) {
        self.v.push(s.v_dc);
        if self.first.is_none() {
            self.first = Some((t, *s));
        }
        self.last = Some((t, *s));
    }

    /// Summary for the link `p`.
    pub fn summary(&self, p: &DcLinkParams) -> Option<DcWindowMetrics> {
        let ((t0, a), (t1, b)) = (self.first?, self.last?);
        let dt = t1 - t0;
        if dt <= 0.0 {
            return None;
        }
        let v_mean = (b.v_integral - a.v_integral) / dt;
        let i_dc = (b.charge_c - a.charge_c) / dt;
        let sag = p.battery_emf_v - v_mean;
        let drift = p.battery_resistance_ohm * p.capacitance_f * (b.v_dc - a.v_dc) / dt;
        Some(DcWindowMetrics {
            v_dc_mean_v: v_mean,
            v_dc_min_v: self.v.min(),
            v_dc_max_v: self.v.max(),
            v_dc_ripple_std_v: self.v.std(),
            i_dc_mean_a: i_dc,
            sag_v: sag,
            resistive_sag_v: p.battery_resistance_ohm * i_dc,
            capacitor_term_v: drift,
        })
    }
}

/// DC-link metrics of one window.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct DcWindowMetrics {
    /// Time-mean v_dc [V] (∫v_dc dt over the window / its length).
    pub v_dc_mean_v: f64,
    /// min v_dc on the sub-step grid [V].
    pub v_dc_min_v: f64,
    /// max v_dc on the sub-step grid [V].
    pub v_dc_max_v: f64,
    /// std v_dc on the sub-step grid [V].
    pub v_dc_ripple_std_v: f64,
    /// Time-mean i_dc [A] (∫i_dc dt / length).
    pub i_dc_mean_a: f64,
    /// Mean sag E_b − v̄_dc [V].
    pub sag_v: f64,
    /// R_b ī_dc [V]: the steady-state sag (module docs of `pmsm::dc_link`).
    pub resistive_sag_v: f64,
    /// R_b C Δv_dc/Δt [V]: sag − R_b ī_dc, the capacitor's share (0 in steady state).
    pub capacitor_term_v: f64,
}

/// Energy balance of the run since t = 0 [J].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct DcEnergy {
    /// ∫E_b i_b dt.
    pub battery_j: f64,
    /// ∫R_b i_b² dt.
    pub battery_loss_j: f64,
    /// ½C v_dc(T)² − ½C v_dc(0)².
    pub capacitor_delta_j: f64,
    /// ∫v_dc i_dc dt.
    pub inverter_j: f64,
    /// Magnetic energy at the end (zero current at t = 0).
    pub magnetic_j: f64,
    /// ∫(3/2)R_s|i|² dt.
    pub copper_j: f64,
    /// ∫T_e Ω dt.
    pub mech_j: f64,
    /// (battery − loss − Δcapacitor − magnetic − copper − mech)/battery [–].
    pub residual_relative: f64,
}

/// `dc_link` section of Test 1's `metrics.json` (present only with `[inverter.dc_link]`).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct DcLinkSummary {
    /// The link.
    pub battery_emf_v: f64,
    /// R_b [Ω].
    pub battery_resistance_ohm: f64,
    /// C [F].
    pub capacitance_f: f64,
    /// Pre-step window (`null` if it holds fewer than two sub-steps).
    pub pre: Option<DcWindowMetrics>,
    /// Post-step window.
    pub post: Option<DcWindowMetrics>,
    /// Energy balance since t = 0.
    pub energy: DcEnergy,
}

/// The DC link in a running Test 1.
#[derive(Clone, Copy, Debug)]
pub struct DcLinkRun {
    /// Parameters.
    pub params: DcLinkParams,
    /// Joint state (its `x` mirrors the simulation's plant state).
    pub state: LinkedState,
    /// Window accumulators.
    pub pre: DcWindowAcc,
    /// Window accumulators.
    pub post: DcWindowAcc,
}

impl DcLinkRun {
    /// At t = 0: v_dc = E_b, every integral 0.
    pub fn new(params: DcLinkParams, x: MachineState) -> Self {
        Self {
            params,
            state: LinkedState { x, link: LinkState::new(&params), ..Default::default() },
            pre: DcWindowAcc::default(),
            post: DcWindowAcc::default(),
        }
    }

    /// Summary, with the machine for the magnetic energy.
    pub fn summary(&self, m: &Machine) -> DcLinkSummary {
        let p = &self.params;
        let s = &self.state;
        let l = &s.link;
        let cap = p.capacitor_energy_j(l.v_dc) - p.capacitor_energy_j(p.initial_voltage());
        let mag = m.magnetic_energy_j(s.x.psi);
        let res = l.battery_j - l.battery_loss_j - cap - mag - s.copper_j - s.mech_j;
        DcLinkSummary {
            battery_emf_v: p.battery_emf_v,
            battery_resistance_ohm: p.battery_resistance_ohm,
            capacitance_f: p.capacitance_f,
            pre: self.pre.summary(p),
            post: self.post.summary(p),
            energy: DcEnergy {
                battery_j: l.battery_j,
                battery_loss_j: l.battery_loss_j,
                capacitor_delta_j: cap,
                inverter_j: l.inverter_j,
                magnetic_j: mag,
                copper_j: s.copper_j,
                mech_j: s.mech_j,
                residual_relative: res / l.battery_j,
            },
        }
    }
}
