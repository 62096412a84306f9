//! `Counter.so`: the 34 fmi2 functions of the test FMU.
#![allow(non_snake_case)]

fmu::export_fmi2!(simple_fmus::Counter);
