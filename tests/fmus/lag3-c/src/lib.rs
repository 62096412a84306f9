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

/// Ramp3 (`ramp3.c`): `y[k] = (k + 1) t` for `k < n` (an array output sized by the structural
/// parameter `n`, start 3), `flags = [steps odd, t >= 0.25]` (a Boolean array of fixed size 2),
/// `steps` (Int32); the step that reaches `stop_at` (start 0.35 s) sets `terminateSimulation`.
/// It defines only the functions levelsim's importer resolves (not all that fmpy resolves).
pub const RAMP3_LIBRARY: &str = env!("RAMP3_SO");

/// Ramp3's `modelDescription.xml`.
pub const RAMP3_MODEL_DESCRIPTION: &str = include_str!("../ramp3.xml");
