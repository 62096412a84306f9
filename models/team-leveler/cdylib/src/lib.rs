//! `TeamLeveler.so`: the fmi2 and fmi3 functions of the TeamLeveler model. `levelsim export`
//! zips this library with the `modelDescription.xml` written from the same variable table.
#![warn(missing_docs)]
#![allow(non_snake_case)]

fmu::export_fmi2!(team_leveler::TeamLevelerModel);
fmu::export_fmi3!(team_leveler::TeamLevelerModel);
