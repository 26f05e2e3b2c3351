//! Helpers shared by the bench targets and examples of this crate (the benchmarks live in the
//! bench targets).

use evtraction::config::{ControllerKind, SpeedSource, Test1Config};
use evtraction::integrator::Method;

/// The config of the Python Test 1 environments' default (`evtraction_rs.envs`): the conventional
/// DTC's references on the encoder, one RK6 step per control period.
pub fn env_test1_config() -> Test1Config {
    let mut cfg = Test1Config::default();
    cfg.control.controller = ControllerKind::Dtc;
    cfg.control.speed_source = SpeedSource::Encoder;
    cfg.integrator.method = Method::Rk6;
    cfg.integrator.n_sub = 1;
    cfg
}
