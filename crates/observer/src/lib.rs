//! MRAS speed and angle observer for the IPMSM (spec motor-control §5)
#![no_std]
