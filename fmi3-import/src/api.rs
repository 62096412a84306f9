//! The FMI 3.0 Co-Simulation functions this importer calls, resolved from the FMU's library.

use crate::Error;
use crate::types::*;
use std::path::Path;

macro_rules! api {
    ($($field:ident : $ty:ty = $sym:literal),* $(,)?) => {
        /// The resolved functions.
        #[allow(missing_docs)]
        #[derive(Clone, Copy)]
        pub struct Api { $(pub $field: $ty,)* }
        impl Api {
            pub(crate) fn load(lib: &libloading::Library, binary: &Path) -> Result<Self, Error> {
                Ok(Self { $($field: {
                    // SAFETY: the symbol is an FMI 3.0 function whose C signature is `$ty`
                    // (fmi3FunctionTypes.h); the library stays loaded as long as `Fmu` lives,
                    // and `Api` copies never outlive it (they live inside `Fmu`).
                    let s: libloading::Symbol<$ty> = unsafe { lib.get($sym.as_bytes()) }
                        .map_err(|_| Error::MissingSymbol {
                            binary: binary.to_path_buf(),
                            symbol: $sym.to_string(),
                        })?;
                    *s
                },)* })
            }
        }
    };
}

api! {
    get_version: fmi3GetVersionTYPE = "fmi3GetVersion",
    instantiate_co_simulation: fmi3InstantiateCoSimulationTYPE = "fmi3InstantiateCoSimulation",
    free_instance: fmi3FreeInstanceTYPE = "fmi3FreeInstance",
    enter_initialization_mode: fmi3EnterInitializationModeTYPE = "fmi3EnterInitializationMode",
    exit_initialization_mode: fmi3InstanceFnTYPE = "fmi3ExitInitializationMode",
    terminate: fmi3InstanceFnTYPE = "fmi3Terminate",
    do_step: fmi3DoStepTYPE = "fmi3DoStep",
    get_float32: fmi3GetTYPE<f32> = "fmi3GetFloat32",
    get_float64: fmi3GetTYPE<f64> = "fmi3GetFloat64",
    get_int8: fmi3GetTYPE<i8> = "fmi3GetInt8",
    get_uint8: fmi3GetTYPE<u8> = "fmi3GetUInt8",
    get_int16: fmi3GetTYPE<i16> = "fmi3GetInt16",
    get_uint16: fmi3GetTYPE<u16> = "fmi3GetUInt16",
    get_int32: fmi3GetTYPE<i32> = "fmi3GetInt32",
    get_uint32: fmi3GetTYPE<u32> = "fmi3GetUInt32",
    get_int64: fmi3GetTYPE<i64> = "fmi3GetInt64",
    get_uint64: fmi3GetTYPE<u64> = "fmi3GetUInt64",
    get_boolean: fmi3GetTYPE<fmi3Boolean> = "fmi3GetBoolean",
    get_string: fmi3GetTYPE<fmi3String> = "fmi3GetString",
    set_float32: fmi3SetTYPE<f32> = "fmi3SetFloat32",
    set_float64: fmi3SetTYPE<f64> = "fmi3SetFloat64",
    set_int8: fmi3SetTYPE<i8> = "fmi3SetInt8",
    set_uint8: fmi3SetTYPE<u8> = "fmi3SetUInt8",
    set_int16: fmi3SetTYPE<i16> = "fmi3SetInt16",
    set_uint16: fmi3SetTYPE<u16> = "fmi3SetUInt16",
    set_int32: fmi3SetTYPE<i32> = "fmi3SetInt32",
    set_uint32: fmi3SetTYPE<u32> = "fmi3SetUInt32",
    set_int64: fmi3SetTYPE<i64> = "fmi3SetInt64",
    set_uint64: fmi3SetTYPE<u64> = "fmi3SetUInt64",
    set_boolean: fmi3SetTYPE<fmi3Boolean> = "fmi3SetBoolean",
    set_string: fmi3SetTYPE<fmi3String> = "fmi3SetString",
}
