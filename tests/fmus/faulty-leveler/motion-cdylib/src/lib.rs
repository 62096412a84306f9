//! `FaultyMotion.so`: the fmi2 and fmi3 functions of TeamMotion's faulty twin (its
//! `modelIdentifier` is `TeamMotion`; a test packs it into a TeamMotion.fmu).
#![allow(non_snake_case)]

fmu::export_fmi2!(faulty_leveler::FaultyMotion);
fmu::export_fmi3!(faulty_leveler::FaultyMotion);
