//! Integration tests: physics against exact solutions and reference data, Test 1 acceptance,
//! determinism and input validation.

mod digests;
mod dtnc;
mod integrator;
mod inverter;
mod open_loop_reference;
mod precision;
mod robustness;
mod sweep;
mod test1_acceptance;
mod test2;
mod validation;
