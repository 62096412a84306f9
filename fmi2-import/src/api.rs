//! The table of the 34 FMI 2.0 functions, resolved from the FMU's shared library.

use crate::ImportError;
use fmi2_sys::*;
use std::path::Path;

macro_rules! api {
    ($($field:ident : $ty:ty = $sym:literal),* $(,)?) => {
        /// All 34 resolved functions.
        #[allow(non_snake_case, missing_docs)]
        #[derive(Clone, Copy)]
        pub struct Api { $(pub $field: $ty,)* }
        impl Api {
            pub(crate) fn load(lib: &libloading::Library, binary: &Path) -> Result<Self, ImportError> {
                Ok(Self { $($field: {
                    // SAFETY: the symbol is an FMI 2.0 function whose C signature is `$ty`
                    // (fmi2FunctionTypes.h); the library stays loaded as long as `Fmu` lives,
                    // and `Api` copies never outlive it (they live inside `Fmu`).
                    let s: libloading::Symbol<$ty> = unsafe { lib.get($sym.as_bytes()) }
                        .map_err(|_| ImportError::MissingSymbol {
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
    get_types_platform: fmi2GetTypesPlatformTYPE = "fmi2GetTypesPlatform",
    get_version: fmi2GetVersionTYPE = "fmi2GetVersion",
    set_debug_logging: fmi2SetDebugLoggingTYPE = "fmi2SetDebugLogging",
    instantiate: fmi2InstantiateTYPE = "fmi2Instantiate",
    free_instance: fmi2FreeInstanceTYPE = "fmi2FreeInstance",
    setup_experiment: fmi2SetupExperimentTYPE = "fmi2SetupExperiment",
    enter_initialization_mode: fmi2ComponentFnTYPE = "fmi2EnterInitializationMode",
    exit_initialization_mode: fmi2ComponentFnTYPE = "fmi2ExitInitializationMode",
    terminate: fmi2ComponentFnTYPE = "fmi2Terminate",
    reset: fmi2ComponentFnTYPE = "fmi2Reset",
    get_real: fmi2GetRealTYPE = "fmi2GetReal",
    get_integer: fmi2GetIntegerTYPE = "fmi2GetInteger",
    get_boolean: fmi2GetBooleanTYPE = "fmi2GetBoolean",
    get_string: fmi2GetStringTYPE = "fmi2GetString",
    set_real: fmi2SetRealTYPE = "fmi2SetReal",
    set_integer: fmi2SetIntegerTYPE = "fmi2SetInteger",
    set_boolean: fmi2SetBooleanTYPE = "fmi2SetBoolean",
    set_string: fmi2SetStringTYPE = "fmi2SetString",
    get_fmu_state: fmi2GetFMUstateTYPE = "fmi2GetFMUstate",
    set_fmu_state: fmi2SetFMUstateTYPE = "fmi2SetFMUstate",
    free_fmu_state: fmi2FreeFMUstateTYPE = "fmi2FreeFMUstate",
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE = "fmi2SerializedFMUstateSize",
    serialize_fmu_state: fmi2SerializeFMUstateTYPE = "fmi2SerializeFMUstate",
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE = "fmi2DeSerializeFMUstate",
    get_directional_derivative: fmi2GetDirectionalDerivativeTYPE = "fmi2GetDirectionalDerivative",
    set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE = "fmi2SetRealInputDerivatives",
    get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE = "fmi2GetRealOutputDerivatives",
    do_step: fmi2DoStepTYPE = "fmi2DoStep",
    cancel_step: fmi2ComponentFnTYPE = "fmi2CancelStep",
    get_status: fmi2GetStatusTYPE = "fmi2GetStatus",
    get_real_status: fmi2GetRealStatusTYPE = "fmi2GetRealStatus",
    get_integer_status: fmi2GetIntegerStatusTYPE = "fmi2GetIntegerStatus",
    get_boolean_status: fmi2GetBooleanStatusTYPE = "fmi2GetBooleanStatus",
    get_string_status: fmi2GetStringStatusTYPE = "fmi2GetStringStatus",
}
