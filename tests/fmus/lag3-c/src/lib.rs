//! Lag3, an FMI 3.0 Co-Simulation test FMU written in C (`lag3.c`, against hand-written minimal
//! FMI 3 declarations): `dx/dt = (u - x) / tau`, stepped exactly for `u` held over the step,
//! `x(t + h) = u + (x - u) exp(-h / tau)`, `x(0) = x0`; `n` counts the steps (UInt32) and
//! `x32` is `x` as a Float32. Tests package [`LIBRARY`] and [`MODEL_DESCRIPTION`] into
//! Lag3.fmu (`binaries/x86_64-linux/Lag3.so`).
#![forbid(unsafe_code)]

/// The compiled binary (`$OUT_DIR/Lag3.so`).
pub const LIBRARY: &str = env!("LAG3_SO");

/// Its `modelDescription.xml`.
pub const MODEL_DESCRIPTION: &str = include_str!("../modelDescription.xml");
