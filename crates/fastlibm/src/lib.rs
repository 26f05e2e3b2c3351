//! # fastlibm — libm's results, faster
//!
//! The project evaluates every transcendental function with the pure-Rust `libm` crate so that a
//! run gives the same bits on every machine (spec motor-control and vehicle, "Decisions"). This
//! crate evaluates some of them faster **without changing a single bit**: each function here
//! performs, lane by lane, the same IEEE-754 operations in the same order as libm's algorithm for
//! that input range, and hands any input outside the covered range to libm itself. Basic IEEE
//! operations are correctly rounded on every platform, so "the same operations" means "the same
//! bits"; the tests compare against libm over millions of inputs and the edge cases.
//!
//! * [`exp`]: eˣ for a fixed-size array of lanes (the DTNC's logsig layers);
//! * [`trig`]: sin and (sin, cos) inlined for the reduced ranges the simulator uses;
//! * [`atan`]: atan for a fixed-size array of lanes (the four wheels' tyre models).
//!
//! [`own`] is the exception: the project's own eˣ, sin/cos and atan kernels, within 1 ulp of the
//! correctly rounded value but **not** libm's bits, for the `fast` integration scheme only.
//!
//! `#![no_std]`, no allocation.
#![no_std]
#![warn(missing_docs)]

pub mod atan;
#[cfg(test)]
mod dd;
pub mod exp;
mod lanes;
pub mod own;
#[cfg(test)]
mod testing;
pub mod trig;
