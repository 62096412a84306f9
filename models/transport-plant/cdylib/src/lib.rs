//! `TransportPlant.so`: the 34 fmi2 and the fmi3 functions of the ODE plant. Linked with an `$ORIGIN` run
//! path so that the `libode.so.8` and `libccd.so.2` shipped next to it in `binaries/linux64/`
//! are found on machines without `libode-dev`.
#![warn(missing_docs)]
#![allow(non_snake_case)]

fmu::export_fmi2!(transport_plant::TransportPlant);
fmu::export_fmi3!(transport_plant::TransportPlant);
