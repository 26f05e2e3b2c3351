//! Test 2: the vehicle with four in-wheel IPMSMs on two shared inverters, electric differential
//! (spec vehicle §6.2 `test2.paper`, §6.3 `test2.hs`, §7; motor-control §2.3, §3, §5, §6).
//!
//! Topology (spec vehicle §0.2): inverter A feeds M1 (front right, wheel 0) and M2 (rear right,
//! wheel 1), inverter B feeds M3 (front left, wheel 2) and M4 (rear left, wheel 3). Each inverter is
//! a master–slave DTC drive ([`dtc::pair`]); the ED (vehicle §5.2) gives one speed reference per
//! side.
//!
//! Coupling (vehicle §2.1, §7, Decisions 6–8): the coupled state is the four machines' electrical
//! states (ψ_d, ψ_q, θ_m) plus the vehicle [`vehicle::State`] (whose wheel speed Ω_i is the **only**
//! mechanical speed), plus per machine the electrical input energy ∫(3/2)v·i dt and the copper loss
//! ∫(3/2)R_s|i|² dt. One control step T_s = 20 µs holds the switch states, the steering angle and the
//! references; N_sub = 4 classical RK4 sub-steps advance the whole coupled state, and every force
//! and torque is evaluated inside every RK4 stage from that stage's state: motor speed G·Ω_i,
//! θ_e = p θ_m with one sin/cos per machine per stage, T_em,i from the stage's flux, wheel torque
//! G·T_em,i into [`vehicle::rhs`], dθ_m/dt = G·Ω_i.
//!
//! Energy balance (vehicle §6.5 #10 extended to the electrical side): DC-link energy
//! E_dc = Σ∫(3/2)v·i_i dt (= ∫V_dc i_dc dt, motor spec §2.1) = E_cu + ΔW_mag + E_drive with
//! W_mag = (3/2)(½L_d i_d² + ½L_q i_q²) per machine, and E_drive = ΔE_kin + E_diss (vehicle).
//! With `[inverter.dc_link]` (off by default) each inverter's V_dc is the state v_dc of its own
//! battery and capacitor, integrated with its two machines (room `dc_link` below); the
//! balance above still holds with v_dc in place of V_dc.
//!
//! Rooms: `config` ([`Test2Config`] and its validation), `coupled` (the coupled ODE
//! [`coupled_rhs`] and its RK4 step), `signals` (the trace schema [`SIGNALS`] and the row builder
//! [`Test2Row`]), `metrics` ([`Test2Metrics`] and their accumulators), `swing` (the swing-mode
//! frequency and growth of each pair), `dc_link` (the inverters' DC links, their metrics and
//! energy balance), `drives` (the two drives in f64, or in f32 behind a
//! [`PairLink`]: `control.precision = "f32"` and the processor-in-the-loop target), `multirate` (the `fast` scheme's vehicle step H with the
//! machines sub-stepped inside, [`crate::integrator`]), `sim` ([`Test2Sim`]: the control step and
//! its recorder).

mod config;
mod coupled;
mod dc_link;
mod drives;
mod metrics;
mod multirate;
mod signals;
mod sim;
mod swing;

pub use config::{
    InitialMaster, SpeedObserverConfig, SpeedObserverKind, TEST2_SPEED_FILTER_TAU_S, Test2Config,
    Test2Output, Test2Scenario, Variant, load_config, speed_loop_inertia_kgm2,
};
pub use coupled::{CoupledState, MotorElectrical, coupled_rhs, coupled_rhs_with};
pub use dc_link::{InverterDcLink, LinkEnergy};
pub use drives::{DcSample, HostPairF32, PairLink, pair_init, pair_sample, pair_settings};
pub use metrics::{
    EnergyMetrics, InverterMetrics, LaunchMetrics, StraightMetrics, Test2Metrics, TurnMetrics,
};
pub use signals::{InverterRow, MotorRow, N_COLS, SIGNALS, Test2Row, VehicleRow};
pub(crate) use sim::Pending2;
pub use sim::{Test2Sim, run, run_for_outputs};
pub use vehicle;
