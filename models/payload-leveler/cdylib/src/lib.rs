//! `PayloadLeveler.so`: the 34 fmi2 and the fmi3 functions of the PayloadLeveler model. `levelsim export`
//! zips this library with the `modelDescription.xml` written from the same variable table.
#![warn(missing_docs)]
#![allow(non_snake_case)]

fmu::export_fmi2!(payload_leveler::PayloadLeveler);
fmu::export_fmi3!(payload_leveler::PayloadLeveler);
