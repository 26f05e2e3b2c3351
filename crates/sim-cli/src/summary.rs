//! Terminal summaries of the scenarios' metrics: the `Display` of each metric type, printed by
//! `sim-cli` after a run (the numbers are those of `metrics.json`, rounded for reading).

use crate::open_loop::OpenLoopMetrics;
use crate::test1::Test1Metrics;
use crate::test2::Test2Metrics;
use std::fmt;

impl fmt::Display for Test1Metrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.speed;
        writeln!(
            f,
            "test1  controller={:?} speed_source={:?}  T_s={} s",
            self.controller, self.speed_source, self.control_period_s
        )?;
        let opt =
            |v: Option<f64>, prec: usize| v.map_or_else(|| "never".to_string(), |x| format!("{x:.prec$}"));
        writeln!(
            f,
            "  speed   overshoot {:.3} %  settle(2%) {} s  dip {} rad/s  recovery {} s{}",
            s.overshoot_pct,
            opt(s.settling_time_2pct_s, 4),
            opt(s.load_step_dip_rad_s, 3),
            opt(s.load_step_recovery_s, 4),
            if s.settled { "" } else { "  (not settled)" }
        )?;
        for (n, w) in [("pre ", &self.windows.pre), ("post", &self.windows.post)] {
            writeln!(
                f,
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
            )?;
        }
        if let Some(fw) = &self.field_weakening {
            let opt =
                |v: Option<f64>, prec: usize| v.map_or_else(|| "-".to_string(), |x| format!("{x:.prec$}"));
            writeln!(
                f,
                "  field weakening  k {:.3}  base speed {:.2} rad/s  max speed {} rad/s  reached {:.2} rad/s",
                fw.voltage_margin,
                fw.base_speed_mech_rad_s,
                opt(fw.max_speed_mech_rad_s, 2),
                fw.speed_max_rad_s
            )?;
            for (n, w) in [("pre ", &fw.pre), ("post", &fw.post)] {
                writeln!(
                    f,
                    "  {n} ψ_max {} Wb  |ψ|/ψ_max {} (ψ*/ψ_max {})  weakened {:.0} %  T_lim {:.2} N·m  limited {:.0} %  |i| {:.1} A",
                    opt(w.flux_limit_mean_wb, 5),
                    opt(w.flux_to_limit_mean, 4),
                    opt(w.flux_ref_to_limit_mean, 4),
                    100.0 * w.flux_weakened_fraction,
                    w.torque_limit_mean_nm,
                    100.0 * w.torque_limited_fraction,
                    w.current_mean_a
                )?;
            }
            let l = &fw.torque_limited;
            writeln!(
                f,
                "  on the torque limit {:.4} s (current {:.4} s, MTPV {:.4} s): T_lim {} N·m  T_e {} N·m  |i| {} A",
                l.time_s,
                l.current_bound_s,
                l.mtpv_bound_s,
                opt(l.torque_limit_mean_nm, 3),
                opt(l.torque_mean_nm, 3),
                opt(l.current_mean_a, 2)
            )?;
        }
        Ok(())
    }
}

impl fmt::Display for Test2Metrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "test2  variant={} speed_source={:?} master={:?}  T_s={} s  {} steps",
            self.variant, self.speed_source, self.master_selection, self.control_period_s, self.steps
        )?;
        match &self.straight {
            Some(s) => writeln!(
                f,
                "  straight [{:.1},{:.1}) s: v_x {:.4} m/s (error {:+.2e})  T_em {:.2}/{:.2}/{:.2}/{:.2} N·m",
                s.t0_s,
                s.t1_s,
                s.speed_mean_mps,
                s.speed_error_mean_mps,
                s.torque_mean_nm[0],
                s.torque_mean_nm[1],
                s.torque_mean_nm[2],
                s.torque_mean_nm[3]
            )?,
            None => writeln!(f, "  straight: window not reached (the run ends at {} s)", self.t_end_s)?,
        }
        for (n, t) in self.turns.iter().enumerate() {
            let Some(t) = t else {
                writeln!(f, "  turn {}: window not reached (the run ends at {} s)", n + 1, self.t_end_s)?;
                continue;
            };
            writeln!(
                f,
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
            )?;
        }
        for i in &self.inverters {
            writeln!(
                f,
                "  inverter {:5}: master switches {}  final M{}  slave |ΔΩ| max {:.4} rad/s (after 1 s {:.4})  DC energy {:.1} J",
                i.side,
                i.master_switches,
                i.master_final,
                i.slave_speed_diff_max_rad_s,
                i.slave_speed_diff_max_after_1s_rad_s,
                i.dc_energy_j
            )?;
        }
        writeln!(
            f,
            "  friction use max {:.4}  ΣF_z error max {:.1e}  energy residual {:.2e} (relative)",
            self.friction_utilisation_max, self.sum_fz_rel_error_max, self.energy_balance_residual_rel
        )
    }
}

impl fmt::Display for OpenLoopMetrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "open-loop: {} rows", self.rows)
    }
}
