//! Four-wheel vehicle body, wheels, tyres, load transfer, steering and electric differential (spec vehicle)
#![no_std]
