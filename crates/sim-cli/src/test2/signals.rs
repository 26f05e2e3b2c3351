//! The Test 2 trace schema (spec vehicle §6.4, Figs 12–14) and the building of its rows.
//!
//! Topics: `/vehicle` (single instance: columns named by the field, `t_s` first), `/motor/1` …
//! `/motor/4` (one field set, columns `motor/N.<field>`) and `/inverter/a`, `/inverter/b` (columns
//! `inverter/a.<field>`). Every signal is sampled at the control instant t_k, before the step's
//! integration; the tyre forces and the load torques are those of the first RK4 stage, i.e. of the
//! sampled state with the step's inputs. Speeds are motor-shaft speeds G·Ω_i (= Ω_i at G = 1).

use super::coupled::CoupledState;
use crate::trace::{RowCursor, Signal, TraceRow, concat_signals};
use crate::trace_row;
use dtc::pair::{self, PairOutput};
use pmsm::{AlphaBeta, PwmDuties};
use vehicle::{Diagnostics, Params};

trace_row! {
    /// `/vehicle`: body state and accelerations (vehicle §6.4, Fig. 12, Fig. 13 a–b).
    pub struct VehicleRow on "/vehicle" {
        /// Time t_k.
        t_s: "s",
        /// Bicycle steering angle δ.
        steer_rad: "rad",
        /// Ground-frame X.
        x_m: "m",
        /// Ground-frame Y.
        y_m: "m",
        /// Heading ψ.
        psi_rad: "rad",
        /// Longitudinal velocity v_x.
        vx_m_s: "m/s",
        /// Lateral velocity v_y.
        vy_m_s: "m/s",
        /// Yaw rate r.
        yaw_rate_rad_s: "rad/s",
        /// a_x = dv_x/dt − r v_y.
        ax_m_s2: "m/s^2",
        /// a_y = dv_y/dt + r v_x.
        ay_m_s2: "m/s^2",
    }
}

trace_row! {
    /// `/motor/N`: one in-wheel machine and its tyre (vehicle §6.4, Fig. 13 c–f, Fig. 14).
    pub struct MotorRow in ["motor/1", "motor/2", "motor/3", "motor/4"] {
        /// Motor-shaft speed G·Ω_i.
        speed_mech_rad_s: "rad/s",
        /// Speed reference of the machine's side (electric differential, vehicle §5.2).
        speed_ref_rad_s: "rad/s",
        /// The drive's speed estimate (MRAS or encoder, motor-control §5).
        speed_est_rad_s: "rad/s",
        /// Air-gap torque T_em,i.
        torque_nm: "N*m",
        /// Load torque T_load,i = (R_w F_x,i + M_rr,i)/G, motor shaft (vehicle §2.2).
        load_torque_nm: "N*m",
        /// Phase current i_a.
        i_a_a: "A",
        /// Phase current i_b.
        i_b_a: "A",
        /// Phase current i_c.
        i_c_a: "A",
        /// Stator current i_sα (Fig. 14 c).
        i_alpha_a: "A",
        /// Stator current i_sβ (Fig. 14 d).
        i_beta_a: "A",
        /// Stator flux magnitude |ψ_s| (plant).
        flux_wb: "Wb",
        /// Stator flux ψ_sα (plant, Fig. 14 e).
        psi_alpha_wb: "Wb",
        /// Stator flux ψ_sβ (plant, Fig. 14 f).
        psi_beta_wb: "Wb",
        /// Load angle δ_i = atan2(ψ_q, ψ_d) (motor-control §2.3).
        load_angle_rad: "rad",
        /// Tyre force F_x (wheel frame).
        fx_n: "N",
        /// Tyre force F_y (wheel frame).
        fy_n: "N",
        /// Normal load F_z.
        fz_n: "N",
        /// Slip ratio κ.
        slip: "1",
        /// Friction utilisation ρ.
        friction_use: "1",
    }
}

trace_row! {
    /// `/inverter/a` (M1, M2, right) and `/inverter/b` (M3, M4, left): one master–slave drive
    /// (motor-control §2.3).
    pub struct InverterRow in ["inverter/a", "inverter/b"] {
        /// Master motor (1..4).
        master: "1",
        /// Master's torque reference T*.
        torque_ref_nm: "N*m",
        /// Master's flux reference |ψ*|.
        flux_ref_wb: "Wb",
        /// Leg state S_a.
        s_a: "1",
        /// Leg state S_b.
        s_b: "1",
        /// Leg state S_c.
        s_c: "1",
        /// DC-link current i_dc = Σ S_x i_x of the pair (motor-control §2.1).
        i_dc_a: "A",
    }
}

/// Number of trace columns.
pub const N_COLS: usize = VehicleRow::LEN + 4 * MotorRow::LEN + 2 * InverterRow::LEN;

const SIGNAL_ARRAY: [Signal; N_COLS] = concat_signals(&[
    &VehicleRow::SIGNALS,
    &MotorRow::SIGNALS[0],
    &MotorRow::SIGNALS[1],
    &MotorRow::SIGNALS[2],
    &MotorRow::SIGNALS[3],
    &InverterRow::SIGNALS[0],
    &InverterRow::SIGNALS[1],
]);

/// Signals of the Test 2 trace, in the column order of [`Test2Row::write`].
pub const SIGNALS: &[Signal] = &SIGNAL_ARRAY;

/// One full Test 2 row: the vehicle, the four motors (M1..M4), the two inverters (A, B).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Test2Row {
    /// `/vehicle`.
    pub vehicle: VehicleRow,
    /// `/motor/1` … `/motor/4`.
    pub motors: [MotorRow; 4],
    /// `/inverter/a`, `/inverter/b`.
    pub inverters: [InverterRow; 2],
}

impl Test2Row {
    /// Writes the row in the order of [`SIGNALS`].
    #[inline]
    pub fn write(&self, out: &mut [f64; N_COLS]) {
        let mut c = RowCursor::new(out);
        c.put(&self.vehicle);
        for m in &self.motors {
            c.put(m);
        }
        for i in &self.inverters {
            c.put(i);
        }
        c.finish();
    }
}

/// What the step loop samples at t_k, for one row.
pub(super) struct Sample<'a> {
    /// Time t_k [s].
    pub t: f64,
    /// The coupled state at t_k.
    pub x: &'a CoupledState,
    /// Vehicle diagnostics of the first RK4 stage.
    pub dg: &'a Diagnostics,
    /// Air-gap torques [N·m].
    pub te: &'a [f64; 4],
    /// Steering angle δ [rad].
    pub delta: f64,
    /// Motor-shaft speed reference per side (A, B) [rad/s].
    pub motor_ref: &'a [f64; 2],
    /// Drive outputs (A, B).
    pub outs: &'a [PairOutput<f64>; 2],
    /// Stator currents i_αβ [A].
    pub i_ab: &'a [AlphaBeta<f64>; 4],
    /// Stator fluxes ψ_αβ [Wb].
    pub psi_ab: &'a [AlphaBeta<f64>; 4],
    /// External PWM duty cycles of inverters A and B over the period, if any (their legs' columns
    /// then hold the duties and i_dc its period average, as Test 1's `ann-pwm` rows).
    pub duties: Option<&'a [PwmDuties; 2]>,
}

impl Sample<'_> {
    /// The row of this sample.
    #[inline]
    pub fn row(&self, p: &Params) -> Test2Row {
        let (x, dg) = (self.x, self.dg);
        let v = &x.vehicle;
        let motor = |i: usize| {
            let side = i / 2;
            let abc = self.i_ab[i].to_abc();
            let psi = x.motors[i].psi;
            MotorRow {
                speed_mech_rad_s: p.motor_speed_mech(v.wheel_speed[i]),
                speed_ref_rad_s: self.motor_ref[side],
                speed_est_rad_s: self.outs[side].speed_mech[i % 2],
                torque_nm: self.te[i],
                load_torque_nm: dg.load_torque_nm[i] / p.gear_ratio,
                i_a_a: abc.a,
                i_b_a: abc.b,
                i_c_a: abc.c,
                i_alpha_a: self.i_ab[i].alpha,
                i_beta_a: self.i_ab[i].beta,
                flux_wb: psi.norm(),
                psi_alpha_wb: self.psi_ab[i].alpha,
                psi_beta_wb: self.psi_ab[i].beta,
                load_angle_rad: pair::load_angle(psi),
                fx_n: dg.fx_n[i],
                fy_n: dg.fy_n[i],
                fz_n: dg.fz_n[i],
                slip: dg.slip_ratio[i],
                friction_use: dg.friction_use[i],
            }
        };
        let inverter = |side: usize| {
            let o = &self.outs[side];
            let s = o.switch;
            let i_sum = (self.i_ab[2 * side] + self.i_ab[2 * side + 1]).to_abc();
            let (legs, i_dc) = match self.duties {
                None => ([s.a() as u8 as f64, s.b() as u8 as f64, s.c() as u8 as f64], s.dc_current(i_sum)),
                Some(d) => (d[side].0, d[side].average_dc_current(i_sum)),
            };
            InverterRow {
                master: (2 * side + o.master + 1) as f64,
                torque_ref_nm: o.torque_ref,
                flux_ref_wb: o.flux_ref,
                s_a: legs[0],
                s_b: legs[1],
                s_c: legs[2],
                i_dc_a: i_dc,
            }
        };
        Test2Row {
            vehicle: VehicleRow {
                t_s: self.t,
                steer_rad: self.delta,
                x_m: v.x,
                y_m: v.y,
                psi_rad: v.psi,
                vx_m_s: v.vx,
                vy_m_s: v.vy,
                yaw_rate_rad_s: v.r,
                ax_m_s2: dg.ax_mps2,
                ay_m_s2: dg.ay_mps2,
            },
            motors: core::array::from_fn(motor),
            inverters: [inverter(0), inverter(1)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field lands in the column named after its topic and field.
    #[test]
    fn columns_are_named_by_topic_and_field_and_written_in_signal_order() {
        let mut r = Test2Row::default();
        r.vehicle.t_s = 0.5;
        r.vehicle.ay_m_s2 = 7.0;
        for (i, m) in r.motors.iter_mut().enumerate() {
            m.speed_mech_rad_s = 10.0 + i as f64;
            m.friction_use = 20.0 + i as f64;
        }
        r.inverters[1].master = 3.0;
        r.inverters[1].i_dc_a = 30.0;
        let mut out = [0.0; N_COLS];
        r.write(&mut out);
        let col = |n: &str| out[SIGNALS.iter().position(|s| s.name == n).unwrap_or_else(|| panic!("{n}"))];
        assert_eq!((col("t_s"), col("ay_m_s2")), (0.5, 7.0));
        for i in 0..4 {
            assert_eq!(col(&format!("motor/{}.speed_mech_rad_s", i + 1)), 10.0 + i as f64);
            assert_eq!(col(&format!("motor/{}.friction_use", i + 1)), 20.0 + i as f64);
        }
        assert_eq!((col("inverter/b.master"), col("inverter/b.i_dc_a")), (3.0, 30.0));
        assert_eq!(SIGNALS[0].name, "t_s");
        for s in SIGNALS {
            let expect = if s.topic == "/vehicle" {
                s.field.to_string()
            } else {
                format!("{}.{}", &s.topic[1..], s.field)
            };
            assert_eq!(s.name, expect);
        }
        let mut names: Vec<&str> = SIGNALS.iter().map(|s| s.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), N_COLS);
    }
}
