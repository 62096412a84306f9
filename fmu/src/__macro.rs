//! Support for [`crate::export_fmi2!`]: the macro body, kept out of the way of the docs.

/// Expands to the 34 `#[no_mangle] extern "C"` fmi2 functions for one model type.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_impl {
    ($m:ty) => {
        use ::std::os::raw::c_char;
        use $crate::types::*;

        /// `"default"`: the FMI 2.0 platform types this binary was built with.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
            $crate::ffi::get_types_platform()
        }
        /// `"2.0"`: the FMI version this binary implements.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const c_char {
            $crate::ffi::get_version()
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: fmi2Component,
            on: fmi2Boolean,
            n: usize,
            cats: *const fmi2String,
        ) -> fmi2Status {
            // SAFETY: pointers checked in the generic body; validity is the importer's contract.
            unsafe { $crate::ffi::set_debug_logging::<$m>(c, on, n, cats) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: fmi2String,
            kind: fmi2Type,
            guid: fmi2String,
            resources: fmi2String,
            functions: *const fmi2CallbackFunctions,
            visible: fmi2Boolean,
            logging_on: fmi2Boolean,
        ) -> fmi2Component {
            // SAFETY: as above.
            unsafe {
                $crate::ffi::instantiate::<$m>(
                    name, kind, guid, resources, functions, visible, logging_on,
                )
            }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
            // SAFETY: as above.
            unsafe { $crate::ffi::free_instance::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: fmi2Component,
            tol_defined: fmi2Boolean,
            tol: fmi2Real,
            start: fmi2Real,
            stop_defined: fmi2Boolean,
            stop: fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe {
                $crate::ffi::setup_experiment::<$m>(c, tol_defined, tol, start, stop_defined, stop)
            }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::enter_initialization_mode::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::exit_initialization_mode::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::terminate::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::reset::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *mut fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_real::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *mut fmi2Integer,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_integer::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *mut fmi2Boolean,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_boolean::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *mut fmi2String,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_string::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_real::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const fmi2Integer,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_integer::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const fmi2Boolean,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_boolean::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const fmi2String,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_string::<$m>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: fmi2Component,
            s: *mut fmi2FMUstate,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_fmu_state::<$m>(c, s) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_fmu_state::<$m>(c, s) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: fmi2Component,
            s: *mut fmi2FMUstate,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::free_fmu_state::<$m>(c, s) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: fmi2Component,
            s: fmi2FMUstate,
            size: *mut usize,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::serialized_fmu_state_size::<$m>(c, s, size) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: fmi2Component,
            s: fmi2FMUstate,
            data: *mut fmi2Byte,
            size: usize,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::serialize_fmu_state::<$m>(c, s, data, size) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: fmi2Component,
            data: *const fmi2Byte,
            size: usize,
            s: *mut fmi2FMUstate,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::deserialize_fmu_state::<$m>(c, data, size, s) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: fmi2Component,
            _unknown: *const fmi2ValueReference,
            _n_unknown: usize,
            _known: *const fmi2ValueReference,
            _n_known: usize,
            _dv_known: *const fmi2Real,
            _dv_unknown: *mut fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_directional_derivative::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            _n: usize,
            _order: *const fmi2Integer,
            _v: *const fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::set_real_input_derivatives::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            _n: usize,
            _order: *const fmi2Integer,
            _v: *mut fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_real_output_derivatives::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: fmi2Component,
            t: fmi2Real,
            h: fmi2Real,
            no_prior: fmi2Boolean,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::do_step::<$m>(c, t, h, no_prior) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::cancel_step::<$m>(c) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: fmi2Component,
            k: fmi2StatusKind,
            v: *mut fmi2Status,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_status::<$m>(c, k, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: fmi2Component,
            k: fmi2StatusKind,
            v: *mut fmi2Real,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_real_status::<$m>(c, k, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: fmi2Component,
            k: fmi2StatusKind,
            v: *mut fmi2Integer,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_integer_status::<$m>(c, k, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: fmi2Component,
            k: fmi2StatusKind,
            v: *mut fmi2Boolean,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_boolean_status::<$m>(c, k, v) }
        }
        /// # Safety
        /// FMI 2.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: fmi2Component,
            k: fmi2StatusKind,
            v: *mut fmi2String,
        ) -> fmi2Status {
            // SAFETY: as above.
            unsafe { $crate::ffi::get_string_status::<$m>(c, k, v) }
        }
    };
}
