//! The physical world of levelsim on Debian's Open Dynamics Engine (`libode-dev`, through
//! bindgen): heightfield and other terrains, skid-steer robots with prismatic pistons and
//! ball-jointed plates, a rigid payload on frictional contacts, and an IMU on the payload.
//!
//! unsafe code lives only in [`sys`] (generated bindings) and [`ode`] (the safe wrapper).
#![warn(missing_docs)]

pub mod config;
pub mod drive;
pub mod features;
pub mod geotiff;
pub mod imu;
pub mod limits;
pub mod ode;
pub mod rng;
pub mod state;
pub mod terrain;
pub mod world;

pub use config::{
    FaultSpec, ImuFilter, ImuModel, ImuSpec, LOOKAHEAD_POINTS, Limits, LookaheadSpec, PayloadSpec,
    PhysicsSpec, PlantConfig, RobotSpec, SlowPiston, StuckPiston, WheelContact, check_range,
};
pub use drive::{ActuatorModel, ActuatorSpec};
pub use features::{Feature, FeatureKind, FeaturesArea, TerrainSpec};
pub use state::PlantState;
pub use terrain::{
    Ground, ISO8608_N0, IsoClass, Nodata, Plank, Terrain, iso8608_components, iso8608_rms,
};
pub use world::{Fault, GRID_TOLERANCE, Plant, RobotSensors, largest_rise, physics_steps};

/// Raw ODE bindings (bindgen over `ode/ode.h`, `d*` only).
#[allow(
    non_upper_case_globals,
    non_camel_case_types,
    non_snake_case,
    dead_code,
    missing_docs,
    clippy::all
)]
pub mod sys {
    include!(concat!(env!("OUT_DIR"), "/ode_bindings.rs"));
}

/// Errors of the plant.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// A configuration value is wrong (the message names the field and the valid range).
    #[error("plant configuration: {0}")]
    Config(String),
    /// A fault during the run.
    #[error("{0}")]
    Fault(world::Fault),
    /// ODE refused to build the world (its message).
    #[error("ODE refused the world: {0}")]
    Ode(String),
    /// A saved state does not fit this plant.
    #[error("plant state: {0}")]
    State(String),
}

#[cfg(test)]
mod tests {
    #[test]
    fn precision_matches_the_library() {
        // dReal in our bindings must be what libode was built with, or memory gets corrupted.
        assert_eq!(std::mem::size_of::<crate::sys::dReal>(), 8);
        assert!(
            crate::ode::has_configuration("ODE_double_precision"),
            "{}",
            crate::ode::configuration()
        );
        assert!(!crate::ode::has_configuration("ODE_single_precision"));
    }
}
