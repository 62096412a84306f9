//! `FaultyPlant.so`: the fmi2 and fmi3 functions of TransportPlant's faulty twin (its
//! `modelIdentifier` is `TransportPlant`; a test packs it into a TransportPlant.fmu).
#![allow(non_snake_case)]

fmu::export_fmi2!(faulty_leveler::FaultyPlant);
fmu::export_fmi3!(faulty_leveler::FaultyPlant);
