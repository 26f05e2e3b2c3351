//! Inverter non-idealities: dead time and device conduction drops (`[inverter]`, off by default).
//!
//! Extends the ideal two-level VSI of spec motor-control §2.1 ([`crate::inverter`]). Leg current
//! i_x [A] is positive out of the leg into the machine.
//!
//! **Dead time.** Each switch turns on t_d [s] after its gate command, and off at once: after every
//! commanded edge of leg x at τ_e both switches are off over [τ_e, τ_e + t_d) and the leg current
//! freewheels through a diode, so the pole sits on the lower rail for i_x > 0 and on the upper rail
//! for i_x < 0 (for i_x = 0 it keeps the rail before the edge). A rising edge with i_x > 0 thus
//! loses t_d·V_dc volt-seconds, a falling edge with i_x < 0 gains them, and over one on–off cycle of
//! the leg the average pole-voltage error is
//!
//! ΔV̄_x = −t_d · f_leg · V_dc · sign(i_x)  [V],
//!
//! f_leg [Hz] the leg's on–off cycle rate (the carrier frequency under PWM). Overlapping dead
//! intervals (pulses shorter than t_d) merge; an interval that runs past the period end carries
//! into the next period ([`Schedule::carry_out`]).
//!
//! **Conduction drops.** The conducting device of a leg on rail u_x ∈ {0, 1} is the switch when
//! current flows from the rail through it (u_x = 1, i_x > 0 or u_x = 0, i_x < 0), else the diode:
//!
//! v_x0 = V_dc u_x − sign(i_x) V_0 − R i_x  [V] (pole to negative rail),
//!
//! with (V_0, R) = (V_ce0, R_on) for the switch and (V_f, 0) for the diode. The leg's loss is
//! p_x = (V_dc u_x − v_x0) i_x = V_0 |i_x| + R i_x² ≥ 0 [W], the DC-link current
//! i_dc = Σ u_x i_x [A], and V_dc i_dc = (3/2) v_αβ·i_αβ + Σ p_x (isolated neutral, Σ i_x = 0).
//! The stator voltage is spec §2.1 with V_dc S_x replaced by v_x0:
//! v_α = (2v_a0 − v_b0 − v_c0)/3, v_β = (v_b0 − v_c0)/√3 [V].
//!
//! **Integration.** A control period's plant sub-steps are cut at every commanded edge and every
//! dead-interval end inside them ([`Schedule::segments`]), as the PWM sub-steps are cut at the
//! switching instants, so each RK4 step sees one gate/dead pattern; inside it the rail of a dead leg,
//! the drop's sign and R·i follow the stage's own current ([`substep`]).

use crate::frames::{Abc, AlphaBeta};
use crate::inverter::{InverterParams, PwmDuties, SwitchState};
use crate::plant::{Machine, MachineState, Magnetics};
use crate::{OdeState, ParamError};

/// The non-ideal inverter of the module docs, built from validated [`InverterParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonIdealInverter {
    /// DC-link voltage V_dc [V].
    pub v_dc: f64,
    /// Dead time t_d [s].
    pub dead_time: f64,
    /// Switch threshold V_ce0 [V].
    pub switch_v0: f64,
    /// Switch slope resistance R_on [Ω].
    pub switch_r_on: f64,
    /// Diode forward voltage V_f [V].
    pub diode_vf: f64,
}

/// What a leg's gates do over a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegMode {
    /// One switch gated on: the leg's rail is the gate level (true = upper).
    Gated(bool),
    /// Dead interval: both switches off; `before` is the rail before the edge (used at i_x = 0).
    Dead {
        /// Rail before the edge.
        before: bool,
    },
}

/// One leg's pole: voltage to the negative rail v_x0 [V], rail u_x (true = upper), loss p_x [W].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pole {
    /// Pole voltage v_x0 [V].
    pub v: f64,
    /// Conducting rail (true = upper).
    pub upper: bool,
    /// Conduction loss V_0|i| + R i² [W].
    pub loss: f64,
}

/// Stator-side result of the three legs at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Legs {
    /// Stator voltage v_αβ [V].
    pub v_ab: AlphaBeta<f64>,
    /// DC-link current i_dc = Σ u_x i_x [A].
    pub i_dc: f64,
    /// Conduction loss Σ p_x [W].
    pub loss: f64,
}

impl NonIdealInverter {
    /// From `[inverter]` (validated here, the field named in the error).
    pub fn new(p: &InverterParams) -> Result<Self, ParamError> {
        p.validate()?;
        Ok(Self {
            v_dc: p.v_dc_v,
            dead_time: p.dead_time_s,
            switch_v0: p.switch_v0_v,
            switch_r_on: p.switch_r_on_ohm,
            diode_vf: p.diode_vf_v,
        })
    }

    /// Pole of one leg in `mode` carrying `i` [A] (module docs).
    #[inline]
    pub fn pole(&self, mode: LegMode, i: f64) -> Pole {
        self.pole_signed(mode, i, sign(i))
    }

    /// [`Self::pole`] with the current's sign `sgn` ∈ {−1, 0, 1} given (held over a segment by
    /// [`substep`]): it picks the dead leg's rail, the conducting device and the sign of V_0.
    #[inline]
    pub fn pole_signed(&self, mode: LegMode, i: f64, sgn: f64) -> Pole {
        let upper = match mode {
            LegMode::Gated(g) => g,
            LegMode::Dead { before } => {
                if sgn > 0.0 {
                    false
                } else if sgn < 0.0 {
                    true
                } else {
                    before
                }
            }
        };
        let through_switch = upper == (sgn > 0.0);
        let (v0, r) = if through_switch { (self.switch_v0, self.switch_r_on) } else { (self.diode_vf, 0.0) };
        let rail = if upper { self.v_dc } else { 0.0 };
        Pole { v: rail - sgn * v0 - r * i, upper, loss: v0 * (sgn * i) + r * i * i }
    }

    /// The three legs in `modes` carrying the phase currents `i` [A] (module docs).
    #[inline]
    pub fn legs(&self, modes: [LegMode; 3], i: Abc<f64>) -> Legs {
        self.legs_signed(modes, i, [sign(i.a), sign(i.b), sign(i.c)])
    }

    /// [`Self::legs`] with the currents' signs given ([`Self::pole_signed`]).
    #[inline]
    pub fn legs_signed(&self, modes: [LegMode; 3], i: Abc<f64>, sgn: [f64; 3]) -> Legs {
        let a = self.pole_signed(modes[0], i.a, sgn[0]);
        let b = self.pole_signed(modes[1], i.b, sgn[1]);
        let c = self.pole_signed(modes[2], i.c, sgn[2]);
        let u = |p: &Pole, i: f64| if p.upper { i } else { 0.0 };
        Legs {
            v_ab: AlphaBeta {
                alpha: (2.0 * a.v - b.v - c.v) / 3.0,
                beta: (b.v - c.v) * (1.0 / 1.732_050_807_568_877_2),
            },
            i_dc: u(&a, i.a) + u(&b, i.b) + u(&c, i.c),
            loss: a.loss + b.loss + c.loss,
        }
    }
}

/// sign(x) ∈ {−1, 0, 1}.
#[inline]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Most commanded edges of one leg in one period: one at the period start, two of a PWM pulse.
const MAX_EDGES: usize = 3;

/// One leg's commanded waveform over a control period and its dead intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LegPlan {
    /// Commanded edges τ_e [s since the period start], ascending; `n` of them.
    edges: [f64; MAX_EDGES],
    n: usize,
    /// A dead interval carried from the previous period ends at τ = `carry` [s] (0: none).
    carry: f64,
    /// Gate level: constant (`duty` None) or centre-aligned PWM with this duty.
    level: bool,
    duty: Option<f64>,
}

impl LegPlan {
    fn gate(&self, tau: f64, ts: f64) -> bool {
        match self.duty {
            None => self.level,
            Some(d) => tau >= 0.5 * ts * (1.0 - d) && tau < 0.5 * ts * (1.0 + d),
        }
    }

    fn mode(&self, tau: f64, ts: f64, td: f64) -> LegMode {
        let g = self.gate(tau, ts);
        let dead = tau < self.carry || self.edges[..self.n].iter().any(|&e| tau >= e && tau < e + td);
        if dead { LegMode::Dead { before: !g } } else { LegMode::Gated(g) }
    }
}

/// The gate and dead-time plan of the three legs over one control period T_s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    legs: [LegPlan; 3],
    ts: f64,
    td: f64,
}

/// One segment of a sub-step with a fixed gate/dead pattern: `[start, start + len)` [s since the
/// period start].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start τ_a [s].
    pub start: f64,
    /// Length [s] (> 0).
    pub len: f64,
    /// Leg modes a, b, c.
    pub modes: [LegMode; 3],
}

/// Most cuts in one sub-step: per leg every edge, every dead-interval end and the carry end.
const MAX_CUTS: usize = 3 * (2 * MAX_EDGES + 1) + 1;

/// Iterator of [`Schedule::segments`].
#[derive(Clone, Debug)]
pub struct Segments {
    plan: Schedule,
    cuts: [f64; MAX_CUTS],
    next: usize,
    end: usize,
    start: f64,
}

impl Iterator for Segments {
    type Item = Segment;
    fn next(&mut self) -> Option<Segment> {
        while self.next < self.end {
            let (a, b) = (self.start, self.cuts[self.next]);
            self.next += 1;
            self.start = b;
            if b > a {
                return Some(Segment { start: a, len: b - a, modes: self.plan.modes_at(0.5 * (a + b)) });
            }
        }
        None
    }
}

impl Schedule {
    /// A period with the legs held at `now` (DTC/DTNC, spec §3.7) after `prev`: an edge at τ = 0 on
    /// each leg that changes. `carry` [s]: the previous period's [`Self::carry_out`]; `ts`, `td` [s].
    pub fn held(prev: SwitchState, now: SwitchState, carry: [f64; 3], ts: f64, td: f64) -> Self {
        let lv = |s: SwitchState| [s.a(), s.b(), s.c()];
        let (p, q) = (lv(prev), lv(now));
        let legs = core::array::from_fn(|x| {
            let mut l = LegPlan { edges: [0.0; MAX_EDGES], n: 0, carry: carry[x], level: q[x], duty: None };
            if p[x] != q[x] {
                l.n = 1;
            }
            l
        });
        Self { legs, ts, td }
    }

    /// A period of centre-aligned PWM with duties `d` (leg x high on [T_s(1 − d_x)/2, T_s(1 + d_x)/2),
    /// [`PwmDuties`]) after a period that ended with the levels `prev_end` ([`Self::end_levels`]).
    pub fn pwm(prev_end: SwitchState, d: PwmDuties, carry: [f64; 3], ts: f64, td: f64) -> Self {
        let pe = [prev_end.a(), prev_end.b(), prev_end.c()];
        let legs = core::array::from_fn(|x| {
            let dx = d.0[x];
            let mut l =
                LegPlan { edges: [0.0; MAX_EDGES], n: 0, carry: carry[x], level: false, duty: Some(dx) };
            if l.gate(0.0, ts) != pe[x] {
                l.n = 1;
            }
            if dx > 0.0 && dx < 1.0 {
                l.edges[l.n] = 0.5 * ts * (1.0 - dx);
                l.edges[l.n + 1] = 0.5 * ts * (1.0 + dx);
                l.n += 2;
            }
            l
        });
        Self { legs, ts, td }
    }

    /// Leg modes at τ [s since the period start].
    pub fn modes_at(&self, tau: f64) -> [LegMode; 3] {
        core::array::from_fn(|x| self.legs[x].mode(tau, self.ts, self.td))
    }

    /// Commanded levels at the period end (input of the next period's [`Self::pwm`]).
    pub fn end_levels(&self) -> SwitchState {
        let g = |x: usize| self.legs[x].gate(self.ts * (1.0 - 1e-12), self.ts);
        SwitchState::from_legs(g(0), g(1), g(2))
    }

    /// How far each leg's dead interval runs into the next period [s] (0: not at all).
    pub fn carry_out(&self) -> [f64; 3] {
        core::array::from_fn(|x| {
            let l = &self.legs[x];
            let mut c = (l.carry - self.ts).max(0.0);
            for &e in &l.edges[..l.n] {
                c = c.max(e + self.td - self.ts);
            }
            c
        })
    }

    /// The fixed-pattern segments of the sub-step [τ₀, τ₀ + h] [s]: cut at every commanded edge
    /// and every dead-interval end strictly inside it; each segment's pattern is its midpoint's.
    pub fn segments(&self, tau0: f64, h: f64) -> Segments {
        let tau1 = tau0 + h;
        let mut cuts = [tau1; MAX_CUTS];
        let mut n = 0;
        let mut push = |e: f64| {
            if e > tau0 && e < tau1 {
                cuts[n] = e;
                n += 1;
            }
        };
        for l in &self.legs {
            push(l.carry);
            for &e in &l.edges[..l.n] {
                push(e);
                push(e + self.td);
            }
        }
        // Equal values under `total_cmp` have equal bits: the unstable sort is deterministic.
        cuts[..n].sort_unstable_by(|a, b| a.total_cmp(b));
        Segments { plan: *self, cuts, next: 0, end: n + 1, start: tau0 }
    }
}

/// Plant state with the energy accumulators of the non-ideal inverter [J].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantEnergy {
    /// Machine state.
    pub x: MachineState,
    /// ∫V_dc i_dc dt: energy drawn from the DC link [J].
    pub dc_j: f64,
    /// ∫Σ p_x dt: inverter conduction loss [J].
    pub inverter_loss_j: f64,
    /// ∫(3/2) R_s |i_dq|² dt: copper loss [J].
    pub copper_j: f64,
    /// ∫T_e Ω dt: air-gap mechanical energy [J].
    pub mech_j: f64,
}

impl OdeState for PlantEnergy {
    #[inline]
    fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            x: self.x.axpy(k, &d.x),
            dc_j: self.dc_j + k * d.dc_j,
            inverter_loss_j: self.inverter_loss_j + k * d.inverter_loss_j,
            copper_j: self.copper_j + k * d.copper_j,
            mech_j: self.mech_j + k * d.mech_j,
        }
    }
}

/// Time derivative of [`PlantEnergy`] with the legs in `modes`, the leg currents' signs `sgn` and
/// load torque `load` [N·m]: the stage's own θ_e and current set the R·i drops (module docs).
#[inline]
pub fn derivative<M: Magnetics>(
    m: &Machine<M>,
    inv: &NonIdealInverter,
    s: &PlantEnergy,
    modes: [LegMode; 3],
    sgn: [f64; 3],
    load: f64,
) -> PlantEnergy {
    let o = m.outputs(&s.x);
    let legs = inv.legs_signed(modes, o.i_ab.to_abc(), sgn);
    let d = m.derivative(&s.x, legs.v_ab, load);
    PlantEnergy {
        x: d,
        dc_j: inv.v_dc * legs.i_dc,
        inverter_loss_j: legs.loss,
        copper_j: m.copper_loss_w(o.i_dq),
        mech_j: o.torque * s.x.speed_mech,
    }
}

/// One plant sub-step [τ₀, τ₀ + h] [s since the period start] of `plan`: RK4 over each of its
/// [`Schedule::segments`], load torque `load` [N·m]. The sign of each leg current, which picks a
/// dead leg's diode and the sign of the threshold drops, is taken at the segment start and held
/// over the segment (a zero crossing inside a segment is seen at the next one, ≤ h later); the
/// R·i drops follow every RK4 stage.
pub fn substep<M: Magnetics>(
    m: &Machine<M>,
    inv: &NonIdealInverter,
    s: &PlantEnergy,
    plan: &Schedule,
    tau0: f64,
    h: f64,
    load: f64,
) -> PlantEnergy {
    let mut s = *s;
    for seg in plan.segments(tau0, h) {
        let i = m.outputs(&s.x).i_ab.to_abc();
        let sgn = [sign(i.a), sign(i.b), sign(i.c)];
        s = crate::rk4_step(&s, seg.start, seg.len, |_, y| derivative(m, inv, y, seg.modes, sgn, load));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MechParams, MotorParams};

    fn inv(td: f64, v0: f64, r: f64, vf: f64) -> NonIdealInverter {
        NonIdealInverter::new(&InverterParams {
            v_dc_v: 400.0,
            dead_time_s: td,
            switch_v0_v: v0,
            switch_r_on_ohm: r,
            diode_vf_v: vf,
            dc_link: None,
        })
        .unwrap()
    }

    /// Average pole voltage of leg a over `periods` periods with a constant leg current `i` [A].
    fn mean_pole(
        inv: &NonIdealInverter,
        i: f64,
        periods: usize,
        plan: impl Fn(usize, SwitchState, [f64; 3], f64) -> Schedule,
    ) -> f64 {
        let (ts, n_sub) = (20e-6, 4);
        let h = ts / n_sub as f64;
        let (mut end, mut carry, mut acc) = (SwitchState::V0, [0.0; 3], 0.0);
        for k in 0..periods {
            let p = plan(k, end, carry, inv.dead_time);
            for j in 0..n_sub {
                for seg in p.segments(j as f64 * h, h) {
                    acc += inv.pole(seg.modes[0], i).v * seg.len;
                }
            }
            end = p.end_levels();
            carry = p.carry_out();
        }
        acc / (periods as f64 * ts)
    }

    #[test]
    fn average_pole_error_is_minus_td_f_vdc_sign_i() {
        let (ts, td) = (20e-6, 2e-6);
        let d = 0.37;
        for i in [12.0, -12.0, 0.0] {
            let sign = if i > 0.0 {
                1.0
            } else if i < 0.0 {
                -1.0
            } else {
                0.0
            };
            // PWM: one on–off cycle per period, f_leg = 1/T_s.
            let pwm = |_: usize, e, c, td| Schedule::pwm(e, PwmDuties([d, 0.5, 0.5]), c, ts, td);
            let ideal = mean_pole(&inv(0.0, 0.0, 0.0, 0.0), i, 50, pwm);
            let dv = mean_pole(&inv(td, 0.0, 0.0, 0.0), i, 50, pwm) - ideal;
            assert!((ideal - d * 400.0).abs() < 1e-9, "{ideal}");
            let expect = -td * (1.0 / ts) * 400.0 * sign;
            assert!((dv - expect).abs() < 1e-9, "i = {i}: {dv} vs {expect}");
            // Held states toggled every period: f_leg = 1/(2 T_s).
            let held = |k: usize, _, c, td| {
                let s = |k: usize| if k % 2 == 1 { SwitchState::V1 } else { SwitchState::V0 };
                Schedule::held(s(k.wrapping_sub(1)), s(k), c, ts, td)
            };
            let dv = mean_pole(&inv(td, 0.0, 0.0, 0.0), i, 50, held)
                - mean_pole(&inv(0.0, 0.0, 0.0, 0.0), i, 50, held);
            let expect = -td * (0.5 / ts) * 400.0 * sign;
            assert!((dv - expect).abs() < 1e-9, "held, i = {i}: {dv} vs {expect}");
        }
        // Device drops with ideal timing: d (V_dc − V_ce0 − R_on i) + (1 − d)(−V_f) for i > 0.
        let i = 12.0;
        let pwm = |_: usize, e, c, td| Schedule::pwm(e, PwmDuties([d, 0.5, 0.5]), c, ts, td);
        let v = mean_pole(&inv(0.0, 1.1, 0.02, 0.9), i, 10, pwm);
        let expect = d * (400.0 - 1.1 - 0.02 * i) - (1.0 - d) * 0.9;
        assert!((v - expect).abs() < 1e-9, "{v} vs {expect}");
    }

    #[test]
    fn short_pulses_merge_and_dead_intervals_carry_over() {
        let (ts, td) = (20e-6, 2e-6);
        // d = 0.05: a 1 µs pulse, shorter than t_d: dead from its rising edge to 2 µs past its fall.
        let p = Schedule::pwm(SwitchState::V0, PwmDuties([0.05, 0.0, 0.0]), [0.0; 3], ts, td);
        let (rise, fall) = (0.5 * ts * 0.95, 0.5 * ts * 1.05);
        assert!(matches!(p.modes_at(rise - 1e-9)[0], LegMode::Gated(false)));
        assert!(matches!(p.modes_at(0.5 * (rise + fall))[0], LegMode::Dead { .. }));
        assert!(matches!(p.modes_at(fall + 1.5e-6)[0], LegMode::Dead { .. }));
        assert!(matches!(p.modes_at(fall + td + 1e-9)[0], LegMode::Gated(false)));
        // d = 0.95: the fall at 19.5 µs leaves a 1.5 µs dead interval for the next period.
        let p = Schedule::pwm(SwitchState::V0, PwmDuties([0.95, 0.0, 0.0]), [0.0; 3], ts, td);
        let c = p.carry_out();
        assert!((c[0] - 1.5e-6).abs() < 1e-15 && c[1] == 0.0, "{c:?}");
        let q = Schedule::pwm(p.end_levels(), PwmDuties([0.5, 0.0, 0.0]), c, ts, td);
        assert!(matches!(q.modes_at(1.4e-6)[0], LegMode::Dead { .. }));
        assert!(matches!(q.modes_at(1.6e-6)[0], LegMode::Gated(false)));
        // Full duty then PWM: an edge at the period start.
        let full = Schedule::pwm(SwitchState::V0, PwmDuties([1.0, 0.0, 0.0]), [0.0; 3], ts, td);
        assert_eq!(full.end_levels(), SwitchState::V1);
        let next = Schedule::pwm(full.end_levels(), PwmDuties([0.5, 0.0, 0.0]), full.carry_out(), ts, td);
        assert_eq!(next.modes_at(1e-6)[0], LegMode::Dead { before: true });
        // Segments cut at the edge and at the end of its dead interval.
        let h = 5e-6;
        let segs: [Segment; 2] = {
            let mut it = Schedule::held(SwitchState::V0, SwitchState::V1, [0.0; 3], ts, td).segments(0.0, h);
            [it.next().unwrap(), it.next().unwrap()]
        };
        assert_eq!(segs[0].modes[0], LegMode::Dead { before: false });
        assert!((segs[0].len - td).abs() < 1e-18 && (segs[1].len - (h - td)).abs() < 1e-18);
        assert_eq!(segs[1].modes[0], LegMode::Gated(true));
    }

    #[test]
    fn powers_balance_at_every_instant() {
        let inv = inv(2e-6, 1.1, 0.02, 0.9);
        let i = AlphaBeta::new(17.0, -9.0).to_abc();
        let modes = [LegMode::Gated(true), LegMode::Dead { before: true }, LegMode::Gated(false)];
        let l = inv.legs(modes, i);
        let p_ac = 1.5 * l.v_ab.dot(i.to_alpha_beta());
        assert!((400.0 * l.i_dc - p_ac - l.loss).abs() < 1e-9, "{l:?}");
        assert!(l.loss > 0.0);
        // Ideal parameters give the switch-state voltage of spec §2.1.
        let ideal = NonIdealInverter::new(&InverterParams::default()).unwrap();
        for s in 0..8u8 {
            let s = SwitchState(s);
            let l = ideal.legs([LegMode::Gated(s.a()), LegMode::Gated(s.b()), LegMode::Gated(s.c())], i);
            let v = s.voltage(400.0);
            assert!((l.v_ab.alpha - v.alpha).abs() < 1e-12 && (l.v_ab.beta - v.beta).abs() < 1e-12);
            assert!((l.i_dc - s.dc_current(i)).abs() < 1e-12 && l.loss == 0.0);
        }
    }

    #[test]
    fn energy_balance_closes_with_dead_time_and_drops() {
        // W_mag(T) − W_mag(0) = E_dc − E_inv − E_cu − E_mech, over 400 PWM periods at low speed.
        let m = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
        let inv = inv(2e-6, 1.1, 0.02, 0.9);
        let (ts, n_sub) = (20e-6, 4);
        let h = ts / n_sub as f64;
        let mut s = PlantEnergy { x: m.initial_state(30.0, 0.1), ..Default::default() };
        let w0 = m.magnetic_energy_j(s.x.psi);
        let (mut end, mut carry) = (SwitchState::V0, [0.0; 3]);
        for k in 0..400 {
            let th = 0.02 * k as f64;
            let (sn, cs) = crate::Real::sin_cos(th);
            let d = PwmDuties([
                0.5 + 0.3 * cs,
                0.5 + 0.3 * (-0.5 * cs + 0.866 * sn),
                0.5 + 0.3 * (-0.5 * cs - 0.866 * sn),
            ]);
            let plan = Schedule::pwm(end, d, carry, ts, 2e-6);
            for j in 0..n_sub {
                s = substep(&m, &inv, &s, &plan, j as f64 * h, h, 2.0);
            }
            end = plan.end_levels();
            carry = plan.carry_out();
        }
        let dw = m.magnetic_energy_j(s.x.psi) - w0;
        let residual = s.dc_j - s.inverter_loss_j - s.copper_j - s.mech_j - dw;
        assert!(s.inverter_loss_j > 0.0 && s.copper_j > 0.0 && s.dc_j.abs() > 0.0, "{s:?}");
        let rel = residual.abs() / s.dc_j.abs().max(s.inverter_loss_j);
        assert!(rel < 1e-6, "residual {residual} J, relative {rel}: {s:?}");
    }
}
