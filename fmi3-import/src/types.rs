//! The FMI 3.0 C types this importer uses: those of `fmi3-sys` (one hand-written set for the
//! export edge and the importer), in their importer's form (`fmi3_sys::importer`: C `bool` as a
//! byte).
#![allow(non_camel_case_types)]

pub use fmi3_sys::importer::*;
