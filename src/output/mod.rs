//! What a run writes: `run.csv` ([`csv`]), `metrics.json` ([`metrics`]: the accumulator
//! and the summary line), the in-memory series ([`series`]) and the PNG plots ([`plots`]).

pub mod arrow;
pub mod csv;
pub mod mcap;
pub mod metrics;
pub mod plots;
pub mod replay;
pub mod series;
