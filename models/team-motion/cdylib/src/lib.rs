//! `TeamMotion.so`: the 34 fmi2 and the fmi3 functions of the TeamMotion model. `levelsim export` zips this
//! library with the `modelDescription.xml` written from the same variable table and
//! `resources/motion.toml`.
#![warn(missing_docs)]
#![allow(non_snake_case)]

fmu::export_fmi2!(team_motion::TeamMotionFmu);
fmu::export_fmi3!(team_motion::TeamMotionFmu);
