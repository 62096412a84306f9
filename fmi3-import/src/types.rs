//! The FMI 3.0 C types this importer uses, written from the standard's headers
//! (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h` of modelica/fmi-standard).
#![allow(non_camel_case_types, non_upper_case_globals, missing_docs)]

use std::os::raw::c_char;

// the types the export edge uses too: one source (`fmi3-sys`)
pub use fmi3_sys::{
    fmi3Discard, fmi3Error, fmi3Fatal, fmi3Float32, fmi3Float64, fmi3Instance,
    fmi3InstanceEnvironment, fmi3OK, fmi3Status, fmi3String, fmi3ValueReference, fmi3Warning,
};
/// C `bool` (one byte); a `u8` here (not `fmi3_sys::fmi3Boolean`, a Rust `bool`), so that a
/// byte other than 0 or 1 from a foreign FMU is no UB.
pub type fmi3Boolean = u8;
pub const fmi3True: fmi3Boolean = 1;
pub const fmi3False: fmi3Boolean = 0;

/// The name of a status.
pub fn status_name(s: fmi3Status) -> &'static str {
    match s {
        fmi3OK => "fmi3OK",
        fmi3Warning => "fmi3Warning",
        fmi3Discard => "fmi3Discard",
        fmi3Error => "fmi3Error",
        fmi3Fatal => "fmi3Fatal",
        _ => "an unknown fmi3Status",
    }
}

pub type fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        env: fmi3InstanceEnvironment,
        status: fmi3Status,
        category: fmi3String,
        message: fmi3String,
    ),
>;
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
