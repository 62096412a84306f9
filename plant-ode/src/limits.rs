//! Bounds and range checks shared by the configuration and the terrain (a module of its own,
//! so that neither imports the other for them).

use serde::{Deserialize, Serialize};

/// Bounds on the quantities a configuration derives from several fields, so that no value
/// that passes the per-field checks can allocate without bound or run for ever.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Heightfield grid points (procedural: (size_x / cell + 1) (size_y / cell + 1); PNG:
    /// pixels). About 24 bytes each (our grid and ODE's copy).
    pub terrain_cells: u64,
    /// Robots.
    pub robots: usize,
    /// Physics steps of one run (duration / physics.step).
    pub physics_steps: u64,
    /// Output rows of one run (duration / step).
    pub output_rows: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            terrain_cells: 4_000_000,
            robots: 256,
            physics_steps: 2_000_000_000,
            output_rows: 50_000_000,
        }
    }
}

/// A number as a user reads it: plain, or in exponent form when very small or large.
fn short(x: f64) -> String {
    let a = x.abs();
    if x != 0.0 && a.is_finite() && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// `seconds` must be a whole number of physics steps of `step` (a delay held as a queue of
/// one entry per step); the message starts with `field: `, as [`check_range`]'s.
pub fn check_whole_steps(field: &str, seconds: f64, step: f64) -> Result<(), String> {
    let n = seconds / step;
    if (n - n.round()).abs() > 1e-6 {
        return Err(format!(
            "{field}: {seconds} s is not a whole number of physics steps ({step} s)"
        ));
    }
    Ok(())
}

/// `value` [unit] must lie in `[min, max]`, written so that NaN fails; a non-zero subnormal
/// is refused too (it means 0, or a typo). The message names the field, the value and the
/// range, and starts with `field: ` (the scenario reader finds the line from that).
pub fn check_range(field: &str, value: f64, min: f64, max: f64, unit: &str) -> Result<(), String> {
    let u = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    // `contains` is false for NaN (and for an empty range)
    if !(min..=max).contains(&value) {
        return Err(format!(
            "{field}: {}{u} must be in [{}, {}]",
            short(value),
            short(min),
            short(max)
        ));
    }
    if value != 0.0 && value.is_subnormal() {
        return Err(format!(
            "{field}: {value:e}{u} is subnormal (below {:e}); write 0 if you mean 0",
            f64::MIN_POSITIVE
        ));
    }
    Ok(())
}
