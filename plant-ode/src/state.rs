//! The dynamic state of a world as plain data (for FMU state save/restore).

/// The dynamic state of a [`Plant`](crate::world::Plant): what, with the configuration it was built from, makes the
/// world continue bit-identically. Plain data; the FMU model serialises it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantState {
    /// Physics steps taken.
    pub steps: u64,
    /// Held IMU roll, pitch \[rad\].
    pub imu_held: [f64; 2],
    /// Held IMU yaw \[rad\] and body rates [rad/s].
    pub imu_extra: [f64; 4],
    /// IMU noise generator state.
    pub imu_rng: u64,
    /// QuickStep's reordering seed.
    pub ode_seed: u64,
    /// Per body: position (3), quaternion w x y z (4), linear (3) and angular (3) velocity, in
    /// the world frame.
    pub bodies: Vec<[f64; 13]>,
    /// Per robot: piston force \[N\], v [m/s], omega [rad/s].
    pub inputs: Vec<[f64; 3]>,
    /// Per robot: the length a stuck piston is locked at \[m\], if it is.
    pub locked: Vec<Option<f64>>,
    /// Per robot: where its stage's brake holds the carriages (x, y deflection \[m\]; 0 on an
    /// axis without a guide), if it does.
    pub stage_lock: Vec<Option<[f64; 2]>>,
    /// Per robot: the ball joint's last force on the plate \[N\], world frame.
    pub coupling: Vec<[f64; 3]>,
    /// Per robot: the look-ahead sensor's held heights \[m\] and whether the last sample was good.
    pub lookahead: Vec<([f64; crate::config::LOOKAHEAD_POINTS], bool)>,
    /// Per robot: the look-ahead profile's held rise and where it tops out \[m\].
    pub lookahead_rise: Vec<[f64; 2]>,
    /// Look-ahead noise and dropout generator state.
    pub lookahead_rng: u64,
    /// Surface pairs in contact at the last step.
    pub touching: Vec<(usize, usize)>,
    /// The IMU device's, the piston drives' and the command link's states (`imu::Imu::state`,
    /// each `drive::Drive::state`, the link's), each section preceded by its length.
    pub devices: Vec<f64>,
    /// The IMU link's loss generator state.
    pub link_rng: u64,
    /// The motion commands' link loss generator state (0 without a link).
    pub command_rng: u64,
}
