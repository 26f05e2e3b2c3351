//! Integration tests of the MRAS observer against the true machine (spec motor-control §5, §8.2).
//! One binary with modules keeps link time down (CONVENTIONS §9).

#[path = "lib/bias.rs"]
mod bias;
#[path = "lib/convergence.rs"]
mod convergence;
#[path = "lib/harness.rs"]
mod harness;
#[path = "lib/robustness.rs"]
mod robustness;
