//! Support for [`crate::export_fmi3!`]: the macro body, kept out of the way of the docs.
//! Generated from a list of the FMI 3.0 functions (`fmi3Functions.h`): every one is exported,
//! the unsupported ones refuse with their reason.

/// Expands to every `#[no_mangle] extern "C"` fmi3 function for one model type, in a private
/// module (so that it can sit beside `export_fmi2!`'s functions in one library).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3_impl {
    ($m:ty) => {
        #[doc(hidden)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        mod __levelsim_fmi3_export {
            use super::*;
            use $crate::fmi3::types::*;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const ::std::os::raw::c_char {
                $crate::fmi3::ffi::get_version()
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(c: fmi3Instance, on: u8, n: usize, cats: *const fmi3String) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_debug_logging::<$m>(c, on, n, cats) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: u8, logging_on: u8, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback) -> fmi3Instance {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::instantiate_other::<$m>("fmi3InstantiateModelExchange", name, logging_on, env, log) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: fmi3String, token: fmi3String, res: fmi3String, visible: u8, logging_on: u8, event_mode_used: u8, early_return_allowed: u8, required: *const fmi3ValueReference, n_required: usize, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, intermediate: fmi3IntermediateUpdateCallback) -> fmi3Instance {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::instantiate_co_simulation::<$m>(name, token, res, visible, logging_on, event_mode_used, early_return_allowed, required, n_required, env, log, intermediate) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: u8, logging_on: u8, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, _clock_update: fmi3ClockUpdateCallback, _lock: fmi3LockPreemptionCallback, _unlock: fmi3UnlockPreemptionCallback) -> fmi3Instance {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::instantiate_other::<$m>("fmi3InstantiateScheduledExecution", name, logging_on, env, log) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::free_instance::<$m>(c) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(c: fmi3Instance, tol_defined: u8, tol: fmi3Float64, start: fmi3Float64, stop_defined: u8, stop: fmi3Float64) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::enter_initialization_mode::<$m>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::exit_initialization_mode::<$m>(c) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::terminate::<$m>(c) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::reset::<$m>(c) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Float64, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_float64::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Float64, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_float64::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Int32, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_int32::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3Int32, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_int32::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3Boolean, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_boolean::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const u8, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_boolean::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *mut fmi3String, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_string::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, v: *const fmi3String, n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_string::<$m>(c, vr, nvr, v, n_values) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Float32, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetFloat32", "Float32", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3Float32, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetFloat32", "Float32", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Int8, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetInt8", "Int8", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3Int8, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetInt8", "Int8", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3UInt8, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetUInt8", "UInt8", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3UInt8, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetUInt8", "UInt8", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Int16, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetInt16", "Int16", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3Int16, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetInt16", "Int16", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3UInt16, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetUInt16", "UInt16", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3UInt16, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetUInt16", "UInt16", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3UInt32, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetUInt32", "UInt32", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3UInt32, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetUInt32", "UInt32", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Int64, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetInt64", "Int64", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3Int64, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetInt64", "Int64", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3UInt64, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetUInt64", "UInt64", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const fmi3UInt64, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetUInt64", "UInt64", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *mut usize, _v: *mut fmi3Binary, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetBinary", "Binary", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _sizes: *const usize, _v: *const fmi3Binary, _n_values: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetBinary", "Binary", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *mut fmi3Clock) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3GetClock", "Clock", $crate::instance::mask::GET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, _v: *const u8) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::no_such_type::<$m>(c, vr, nvr, "fmi3SetClock", "Clock", $crate::instance::mask::SET) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: fmi3Instance, vr: fmi3ValueReference, n: *mut usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_number_of_variable_dependencies::<$m>(c, vr, n) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(c: fmi3Instance, dependent: fmi3ValueReference, e1: *mut usize, independents: *mut fmi3ValueReference, e2: *mut usize, kinds: *mut fmi3DependencyKind, n: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_variable_dependencies::<$m>(c, dependent, e1, independents, e2, kinds, n) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::get_fmu_state::<$m>(c, s) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::set_fmu_state::<$m>(c, s) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::free_fmu_state::<$m>(c, s) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::serialized_fmu_state_size::<$m>(c, s, size) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, data: *mut fmi3Byte, size: usize) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::serialize_fmu_state::<$m>(c, s, data, size) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(c: fmi3Instance, data: *const fmi3Byte, size: usize, s: *mut fmi3FMUState) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::deserialize_fmu_state::<$m>(c, data, size, s) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, no_prior: u8, ev: *mut fmi3Boolean, term: *mut fmi3Boolean, early: *mut fmi3Boolean, last: *mut fmi3Float64) -> fmi3Status {
                // SAFETY: pointers checked in the generic body; validity is the importer's contract.
                unsafe { $crate::fmi3::ffi::do_step::<$m>(c, t, h, no_prior, ev, term, early, last) }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3EnterEventMode", $crate::instance::mask::FMU_STATE, "has no event mode (hasEventMode=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3EnterStepMode", $crate::instance::mask::FMU_STATE, "has no event mode, so it never leaves Step Mode (hasEventMode=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: fmi3Instance, _a: *mut fmi3Boolean, _b: *mut fmi3Boolean, _counters: *mut fmi3Boolean, _d: *mut fmi3Boolean, _e: *mut fmi3Boolean, _f: *mut fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3UpdateDiscreteStates", $crate::instance::mask::FMU_STATE, "has no event mode (hasEventMode=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3EvaluateDiscreteStates", $crate::instance::mask::FMU_STATE, "does not evaluate discrete states (providesEvaluateDiscreteStates=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: fmi3Instance, _u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sens: *mut fmi3Float64, _nsens: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetDirectionalDerivative", $crate::instance::mask::FMU_STATE, "does not provide directional derivatives (providesDirectionalDerivatives=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: fmi3Instance, _u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sens: *mut fmi3Float64, _nsens: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetAdjointDerivative", $crate::instance::mask::FMU_STATE, "does not provide adjoint derivatives (providesAdjointDerivatives=\"false\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3EnterConfigurationMode", $crate::instance::mask::FMU_STATE, "has no structural parameters (no configuration mode)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3ExitConfigurationMode", $crate::instance::mask::FMU_STATE, "has no structural parameters (no configuration mode)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _i: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetIntervalDecimal", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetIntervalFraction", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetShiftDecimal", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _counters: *mut fmi3UInt64, _r: *mut fmi3UInt64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetShiftFraction", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetIntervalDecimal", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetIntervalFraction", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetShiftDecimal", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _counters: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetShiftFraction", $crate::instance::mask::FMU_STATE, "has no clocks") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3EnterContinuousTimeMode", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: fmi3Instance, _no_prior: u8, _a: *mut fmi3Boolean, _b: *mut fmi3Boolean) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3CompletedIntegratorStep", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, _t: fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetTime", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(c: fmi3Instance, _x: *const fmi3Float64, _n: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3SetContinuousStates", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetContinuousStateDerivatives", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetEventIndicators", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetContinuousStates", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: fmi3Instance, _x: *mut fmi3Float64, _n: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetNominalsOfContinuousStates", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, _n: *mut usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetNumberOfEventIndicators", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, _n: *mut usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetNumberOfContinuousStates", $crate::instance::mask::FMU_STATE, "is a Co-Simulation FMU only (no <ModelExchange> in its model description)") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _o: *const fmi3Int32, _v: *mut fmi3Float64, _nv: usize) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3GetOutputDerivatives", $crate::instance::mask::FMU_STATE, "provides no output derivatives (maxOutputDerivativeOrder=\"0\")") }
            }
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(c: fmi3Instance, _clock: fmi3ValueReference, _t: fmi3Float64) -> fmi3Status {
                // SAFETY: only the instance pointer is used, and checked.
                unsafe { $crate::fmi3::ffi::unsupported::<$m>(c, "fmi3ActivateModelPartition", $crate::instance::mask::FMU_STATE, "is not a Scheduled Execution FMU") }
            }
        }
    };
}
