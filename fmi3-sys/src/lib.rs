//! The FMI 3.0 C types of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`, written by hand from
//! the standard (FMI 3.0.2), for exporters and importers alike (as `fmi2-sys` is for FMI 2.0).
//! Only types and constants: no functions, no dependencies.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]
#![warn(missing_docs)]

use std::os::raw::{c_char, c_int, c_uint, c_void};

/// `fmi3Instance`: the FMU's opaque instance pointer.
pub type fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's opaque token, handed back to its callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: an opaque saved state.
pub type fmi3FMUState = *mut c_void;
/// `fmi3ValueReference`: unique over all variables of an FMU (unlike FMI 2.0: per type).
pub type fmi3ValueReference = c_uint;
/// `fmi3Float32`.
pub type fmi3Float32 = f32;
/// `fmi3Float64`.
pub type fmi3Float64 = f64;
/// `fmi3Int8`.
pub type fmi3Int8 = i8;
/// `fmi3UInt8`.
pub type fmi3UInt8 = u8;
/// `fmi3Int16`.
pub type fmi3Int16 = i16;
/// `fmi3UInt16`.
pub type fmi3UInt16 = u16;
/// `fmi3Int32`.
pub type fmi3Int32 = i32;
/// `fmi3UInt32`.
pub type fmi3UInt32 = u32;
/// `fmi3Int64`.
pub type fmi3Int64 = i64;
/// `fmi3UInt64`.
pub type fmi3UInt64 = u64;
/// `fmi3Boolean`: C's `bool` (one byte). An exporter reads incoming arrays as bytes and checks
/// them: a byte other than 0 or 1 is not a valid Rust `bool`.
pub type fmi3Boolean = bool;
/// `fmi3Char`.
pub type fmi3Char = c_char;
/// `fmi3String`.
pub type fmi3String = *const fmi3Char;
/// `fmi3Byte`.
pub type fmi3Byte = u8;
/// `fmi3Binary`: a pointer to bytes (its length travels in `valueSizes`).
pub type fmi3Binary = *const fmi3Byte;
/// `fmi3Clock`: C's `bool`.
pub type fmi3Clock = bool;

/// `fmi3True`.
pub const fmi3True: fmi3Boolean = true;
/// `fmi3False`.
pub const fmi3False: fmi3Boolean = false;
/// `fmi3ClockActive`.
pub const fmi3ClockActive: fmi3Clock = true;
/// `fmi3ClockInactive`.
pub const fmi3ClockInactive: fmi3Clock = false;

/// `fmi3Status` (the same numbers as FMI 2.0's, without `fmi2Pending`).
pub type fmi3Status = c_int;
/// `fmi3OK`.
pub const fmi3OK: fmi3Status = 0;
/// `fmi3Warning`.
pub const fmi3Warning: fmi3Status = 1;
/// `fmi3Discard`.
pub const fmi3Discard: fmi3Status = 2;
/// `fmi3Error`.
pub const fmi3Error: fmi3Status = 3;
/// `fmi3Fatal`.
pub const fmi3Fatal: fmi3Status = 4;

/// `fmi3DependencyKind`.
pub type fmi3DependencyKind = c_int;
/// `fmi3Independent`.
pub const fmi3Independent: fmi3DependencyKind = 0;
/// `fmi3Constant`.
pub const fmi3Constant: fmi3DependencyKind = 1;
/// `fmi3Fixed`.
pub const fmi3Fixed: fmi3DependencyKind = 2;
/// `fmi3Tunable`.
pub const fmi3Tunable: fmi3DependencyKind = 3;
/// `fmi3Discrete`.
pub const fmi3Discrete: fmi3DependencyKind = 4;
/// `fmi3Dependent`.
pub const fmi3Dependent: fmi3DependencyKind = 5;

/// `fmi3IntervalQualifier`.
pub type fmi3IntervalQualifier = c_int;
/// `fmi3IntervalNotYetKnown`.
pub const fmi3IntervalNotYetKnown: fmi3IntervalQualifier = 0;
/// `fmi3IntervalUnchanged`.
pub const fmi3IntervalUnchanged: fmi3IntervalQualifier = 1;
/// `fmi3IntervalChanged`.
pub const fmi3IntervalChanged: fmi3IntervalQualifier = 2;

/// `fmi3LogMessageCallback`: not variadic (FMI 2.0's logger was), and without the instance name.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
/// `fmi3IntermediateUpdateCallback`: (env, intermediateUpdateTime, intermediateVariableSetRequested,
/// intermediateVariableGetAllowed, intermediateStepFinished, canReturnEarly,
/// earlyReturnRequested*, earlyReturnTime*).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
/// `fmi3ClockUpdateCallback` (Scheduled Execution).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

/// `fmi3Version`, the string `fmi3GetVersion` returns.
pub const fmi3Version: &str = "3.0";

/// The platform tuple of the binaries folder for the target this crate is built for
/// (`binaries/<tuple>/`; levelsim builds for x86_64 Linux).
pub const PLATFORM_TUPLE: &str = if cfg!(all(target_arch = "x86_64", target_os = "linux")) {
    "x86_64-linux"
} else if cfg!(all(target_arch = "aarch64", target_os = "linux")) {
    "aarch64-linux"
} else {
    "unsupported-platform"
};

/// Every function of `fmi3Functions.h` (FMI 3.0.2): what an FMI 3.0 binary exports, whichever
/// interface types it supports (unsupported calls refuse at run time).
pub const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3ActivateModelPartition",
    "fmi3CompletedIntegratorStep",
    "fmi3DeserializeFMUState",
    "fmi3DoStep",
    "fmi3EnterConfigurationMode",
    "fmi3EnterContinuousTimeMode",
    "fmi3EnterEventMode",
    "fmi3EnterInitializationMode",
    "fmi3EnterStepMode",
    "fmi3EvaluateDiscreteStates",
    "fmi3ExitConfigurationMode",
    "fmi3ExitInitializationMode",
    "fmi3FreeFMUState",
    "fmi3FreeInstance",
    "fmi3GetAdjointDerivative",
    "fmi3GetBinary",
    "fmi3GetBoolean",
    "fmi3GetClock",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetContinuousStates",
    "fmi3GetDirectionalDerivative",
    "fmi3GetEventIndicators",
    "fmi3GetFMUState",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt16",
    "fmi3GetInt32",
    "fmi3GetInt64",
    "fmi3GetInt8",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetOutputDerivatives",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3GetString",
    "fmi3GetUInt16",
    "fmi3GetUInt32",
    "fmi3GetUInt64",
    "fmi3GetUInt8",
    "fmi3GetVariableDependencies",
    "fmi3GetVersion",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateScheduledExecution",
    "fmi3Reset",
    "fmi3SerializeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SetBinary",
    "fmi3SetBoolean",
    "fmi3SetClock",
    "fmi3SetContinuousStates",
    "fmi3SetDebugLogging",
    "fmi3SetFMUState",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt16",
    "fmi3SetInt32",
    "fmi3SetInt64",
    "fmi3SetInt8",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3SetString",
    "fmi3SetTime",
    "fmi3SetUInt16",
    "fmi3SetUInt32",
    "fmi3SetUInt64",
    "fmi3SetUInt8",
    "fmi3Terminate",
    "fmi3UpdateDiscreteStates",
];

/// Human name of a status.
pub fn status_name(s: fmi3Status) -> &'static str {
    match s {
        fmi3OK => "fmi3OK",
        fmi3Warning => "fmi3Warning",
        fmi3Discard => "fmi3Discard",
        fmi3Error => "fmi3Error",
        fmi3Fatal => "fmi3Fatal",
        _ => "fmi3Status(?)",
    }
}

/// The function types of `fmi3FunctionTypes.h` as an importer calls a foreign FMU through
/// them (`fmi3-import`): the same signatures, with every C `bool` as a byte
/// ([`importer::fmi3Boolean`] is a `u8`, not the [`crate::fmi3Boolean`] an exporter's own entry
/// points take), so that a byte other than 0 or 1 from a foreign FMU is a value to refuse, not
/// undefined behaviour. Only the functions a Co-Simulation run calls.
pub mod importer {
    #![allow(missing_docs)]
    use std::os::raw::c_char;

    pub use crate::{
        fmi3Discard, fmi3Error, fmi3Fatal, fmi3Float32, fmi3Float64, fmi3Instance,
        fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3OK, fmi3Status, fmi3String,
        fmi3ValueReference, fmi3Warning, status_name,
    };
    /// C `bool` (one byte); a `u8` here (not `fmi3_sys::fmi3Boolean`, a Rust `bool`), so that a
    /// byte other than 0 or 1 from a foreign FMU is no UB.
    pub type fmi3Boolean = u8;
    pub const fmi3True: fmi3Boolean = 1;
    pub const fmi3False: fmi3Boolean = 0;

    /// `fmi3IntermediateUpdateCallback` (we pass NULL).
    pub type fmi3IntermediateUpdateCallback = Option<
        unsafe extern "C" fn(
            env: fmi3InstanceEnvironment,
            time: fmi3Float64,
            set_requested: fmi3Boolean,
            get_allowed: fmi3Boolean,
            step_finished: fmi3Boolean,
            can_return_early: fmi3Boolean,
            early_return_requested: *mut fmi3Boolean,
            early_return_time: *mut fmi3Float64,
        ),
    >;

    pub type fmi3GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
    pub type fmi3InstantiateCoSimulationTYPE = unsafe extern "C" fn(
        instance_name: fmi3String,
        instantiation_token: fmi3String,
        resource_path: fmi3String,
        visible: fmi3Boolean,
        logging_on: fmi3Boolean,
        event_mode_used: fmi3Boolean,
        early_return_allowed: fmi3Boolean,
        required_intermediate_variables: *const fmi3ValueReference,
        n_required_intermediate_variables: usize,
        instance_environment: fmi3InstanceEnvironment,
        log_message: fmi3LogMessageCallback,
        intermediate_update: fmi3IntermediateUpdateCallback,
    ) -> fmi3Instance;
    pub type fmi3FreeInstanceTYPE = unsafe extern "C" fn(fmi3Instance);
    pub type fmi3EnterInitializationModeTYPE = unsafe extern "C" fn(
        instance: fmi3Instance,
        tolerance_defined: fmi3Boolean,
        tolerance: fmi3Float64,
        start_time: fmi3Float64,
        stop_time_defined: fmi3Boolean,
        stop_time: fmi3Float64,
    ) -> fmi3Status;
    pub type fmi3InstanceFnTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
    /// `fmi3Get<T>` for a plain-data `T`.
    pub type fmi3GetTYPE<T> = unsafe extern "C" fn(
        instance: fmi3Instance,
        vrs: *const fmi3ValueReference,
        n_vrs: usize,
        values: *mut T,
        n_values: usize,
    ) -> fmi3Status;
    /// `fmi3Set<T>` for a plain-data `T`.
    pub type fmi3SetTYPE<T> = unsafe extern "C" fn(
        instance: fmi3Instance,
        vrs: *const fmi3ValueReference,
        n_vrs: usize,
        values: *const T,
        n_values: usize,
    ) -> fmi3Status;
    pub type fmi3DoStepTYPE = unsafe extern "C" fn(
        instance: fmi3Instance,
        current_communication_point: fmi3Float64,
        communication_step_size: fmi3Float64,
        no_set_fmu_state_prior_to_current_point: fmi3Boolean,
        event_handling_needed: *mut fmi3Boolean,
        terminate_simulation: *mut fmi3Boolean,
        early_return: *mut fmi3Boolean,
        last_successful_time: *mut fmi3Float64,
    ) -> fmi3Status;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn booleans_are_one_byte_and_statuses_match_fmi2_numbers() {
        assert_eq!(std::mem::size_of::<fmi3Boolean>(), 1);
        assert_eq!(std::mem::size_of::<fmi3ValueReference>(), 4);
        assert_eq!(
            (fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal),
            (0, 1, 2, 3, 4)
        );
        assert_eq!(status_name(fmi3Discard), "fmi3Discard");
    }
}
