//! Integration tests of the vehicle crate (spec vehicle §8 anchor, §6.5 sanity checks, balances).
//! One test binary with modules (CONVENTIONS 9).

mod common;

mod anchor;
mod balances;
mod differential;
mod params;
mod sanity;
mod start;
mod turning;
mod tyre;
