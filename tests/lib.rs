//! Integration tests: physics against exact solutions and reference data, Test 1 acceptance,
//! determinism and input validation.

mod dc_link;
mod digests;
mod dtnc;
mod field_weakening;
mod integrator;
mod inverter;
mod open_loop_reference;
mod precision;
mod robustness;
mod saturation;
mod sweep;
mod test1_acceptance;
mod test2;
mod test2_dc_link;
mod validation;
