//! Fixed-size MLP inference and Levenberg-Marquardt training for the DTNC switching controller (spec motor-control §7)
#![no_std]
