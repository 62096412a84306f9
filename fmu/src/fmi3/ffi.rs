//! The C edge of FMI 3.0: generic bodies of the `fmi3*` functions. [`crate::export_fmi3!`]
//! wraps each in a `#[no_mangle] extern "C"` function for one model type.
//!
//! Same rules as [`crate::ffi`] (whose pointer checks, `catch_unwind` wrapper and FMU-state
//! bodies these reuse): every pointer is checked, every refusal is logged with its reason through
//! the importer's `fmi3LogMessageCallback`, nothing unwinds into C. C `bool` arguments arrive as
//! bytes (`u8`) and arrays of `fmi3Boolean` are read as bytes: a byte other than 0 or 1 is
//! refused, never turned into a Rust `bool`.
//!
//! # Safety
//! As [`crate::ffi`]: the importer passes NULL or pointers valid for the counts it passes.
#![allow(clippy::missing_safety_doc)]

use super::{TIME_VR, type_name, variable, what_is};
use crate::Model;
use crate::ffi::{c_str, refused, slice_in, slice_out, with};
use crate::instance::{Api, Instance, Logger, mask};
use fmi2_sys::{fmi2Boolean, fmi2Discard, fmi2String};
use fmi3_sys::*;
use modeldescription::VarType;
use std::os::raw::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

type R<T> = Result<T, (fmi3Status, String)>;

/// `fmi3GetVersion`.
pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: u8,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: module contract; the FMI 2.0 body checks the same pointers.
    unsafe { crate::ffi::set_debug_logging::<M>(c, fmi2Boolean::from(on != 0), n, categories) }
}

fn logger_for(
    log: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    name: Option<&str>,
    logging_on: u8,
) -> Logger {
    Logger::new_fmi3(log, env, name.unwrap_or("?"), logging_on != 0)
}

/// `fmi3InstantiateCoSimulation`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: u8,
    logging_on: u8,
    event_mode_used: u8,
    _early_return_allowed: u8,
    required_intermediate: *const fmi3ValueReference,
    n_required_intermediate: usize,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let name = unsafe { c_str(instance_name) };
        // FMI 3.0 allows a NULL logMessage: then nothing is logged.
        let logger = logger_for(log, env, name, logging_on);
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            logger.error(&format!("{F}: instanceName is NULL, empty or not UTF-8"));
            return std::ptr::null_mut();
        };
        if event_mode_used != 0 {
            logger.error(&format!(
                "{F}: eventModeUsed = true, but {} has no event mode (hasEventMode=\"false\")",
                M::IDENTIFIER
            ));
            return std::ptr::null_mut();
        }
        if n_required_intermediate > 0 {
            let first = if required_intermediate.is_null() {
                String::new()
            } else {
                // SAFETY: non-null with a count > 0: at least one element (FMI contract).
                format!(" (the first is {})", unsafe { *required_intermediate })
            };
            logger.error(&format!(
                "{F}: {n_required_intermediate} requiredIntermediateVariables{first}, but {} \
                 provides no intermediate update (providesIntermediateUpdate=\"false\")",
                M::IDENTIFIER
            ));
            return std::ptr::null_mut();
        }
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let Some(token) = (unsafe { c_str(instantiation_token) }) else {
            logger.error(&format!("{F}: instantiationToken is NULL or not UTF-8"));
            return std::ptr::null_mut();
        };
        // FMI 3.0: a native path to resources/ (with a trailing separator), not a URI.
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let resources = match unsafe { c_str(resource_path) } {
            None | Some("") => None,
            Some(p) => {
                let path = std::path::PathBuf::from(p);
                if path.is_dir() {
                    Some(path)
                } else {
                    logger.log(
                        fmi3Warning,
                        "logStatusWarning",
                        &format!(
                            "{F}: resourcePath `{p}` is not a folder; continuing without resources"
                        ),
                    );
                    None
                }
            }
        };
        match Instance::<M>::new_with_api(Api::Fmi3, name, token, resources, logger) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as fmi3Instance,
            Err(_) => std::ptr::null_mut(),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange` and `fmi3InstantiateScheduledExecution`: refused with the
/// reason (no `<ModelExchange>`/`<ScheduledExecution>` in the model description).
pub unsafe fn instantiate_other<M: Model>(
    function: &str,
    instance_name: fmi3String,
    logging_on: u8,
    env: fmi3InstanceEnvironment,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: NULL or a NUL-terminated string (FMI contract).
        let name = unsafe { c_str(instance_name) };
        logger_for(log, env, name, logging_on).error(&format!(
            "{function}: {} is a Co-Simulation FMU only; use fmi3InstantiateCoSimulation",
            M::IDENTIFIER
        ));
    }));
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: module contract.
    unsafe { crate::ffi::free_instance::<M>(c) }
}

/// `fmi3EnterInitializationMode`: FMI 2.0's `fmi2SetupExperiment` and
/// `fmi2EnterInitializationMode` in one call.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: u8,
    tolerance: fmi3Float64,
    start: fmi3Float64,
    stop_defined: u8,
    stop: fmi3Float64,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start,
                (stop_defined != 0).then_some(stop),
            )
            .map_err(refused)?;
            inst.enter_initialization_mode().map_err(refused)?;
            Ok(fmi3OK)
        })
    }
}

/// `fmi3ExitInitializationMode`: to Step Mode (there is no event mode).
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::exit_initialization_mode::<M>(c) }
}

/// `fmi3Terminate`.
pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::terminate::<M>(c) }
}

/// `fmi3Reset`.
pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::reset::<M>(c) }
}

/// For each FMI 3.0 value reference: the FMI 2.0 (per-type) one of a table variable of type
/// `t`, or None for `time` (only when `t` is Real). Anything else is refused, naming what the
/// value reference is.
fn local_vrs<M: Model>(
    inst: &Instance<M>,
    function: &str,
    t: VarType,
    vrs: &[fmi3ValueReference],
) -> Result<Vec<Option<u32>>, (fmi3Status, String)> {
    vrs.iter()
        .map(|&vr| {
            if vr == TIME_VR && t == VarType::Real {
                return Ok(None);
            }
            match variable(inst.table(), vr) {
                Some(v) if v.var_type() == t => Ok(Some(v.vr)),
                _ => Err(refused(format!(
                    "{function}: value reference {vr} is not a {} variable of {}: it is {}",
                    type_name(t),
                    M::IDENTIFIER,
                    what_is(inst.table(), vr)
                ))),
            }
        })
        .collect()
}

/// Every variable is a scalar: one value per value reference.
fn scalar_count<M: Model>(function: &str, nvr: usize, n_values: usize) -> R<()> {
    if n_values == nvr {
        Ok(())
    } else {
        Err(refused(format!(
            "{function}: nValues = {n_values} but nValueReferences = {nvr}: every variable of {} \
             is a scalar (one value each)",
            M::IDENTIFIER
        )))
    }
}

/// The common part of the typed getters: state, pointers, `nValues == nValueReferences`, the
/// value references' types; then `read` with the per-type value references of the non-`time`
/// entries, whose results (converted) are scattered into `values`; `time` gives `time_value`.
#[allow(clippy::too_many_arguments)]
unsafe fn get_values<M: Model, T: Copy, U: Copy + Default>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    function: &'static str,
    t: VarType,
    read: impl FnOnce(&mut Instance<M>, &[u32], &mut [U]) -> Result<(), String>,
    convert: impl Fn(U) -> T,
    time_value: impl Fn(f64) -> T,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.allowed(function, mask::GET).map_err(refused)?;
            let vrs = slice_in(vr, nvr, function, "valueReferences").map_err(refused)?;
            scalar_count::<M>(function, nvr, n_values)?;
            let out = slice_out(values, n_values, function, "values").map_err(refused)?;
            let local = local_vrs(inst, function, t, vrs)?;
            let per_type: Vec<u32> = local.iter().flatten().copied().collect();
            let mut got = vec![U::default(); per_type.len()];
            read(inst, &per_type, &mut got).map_err(refused)?;
            let time = inst.time();
            let mut it = got.into_iter();
            for (o, l) in out.iter_mut().zip(&local) {
                *o = match l {
                    Some(_) => convert(it.next().unwrap_or_default()),
                    None => time_value(time),
                };
            }
            // values that are not the initial state's yet (logged as a warning)
            Ok(if inst.take_get_warning() {
                fmi3Warning
            } else {
                fmi3OK
            })
        })
    }
}

/// `fmi3GetFloat64` (value reference 0 is `time`).
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        get_values::<M, f64, f64>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3GetFloat64",
            VarType::Real,
            |i, v, o| i.get_real(v, o),
            |x| x,
            |t| t,
        )
    }
}

/// `fmi3GetInt32`.
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        get_values::<M, i32, i32>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3GetInt32",
            VarType::Integer,
            |i, v, o| i.get_integer(v, o),
            |x| x,
            |_| 0,
        )
    }
}

/// `fmi3GetBoolean`.
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        get_values::<M, bool, fmi2Boolean>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3GetBoolean",
            VarType::Boolean,
            |i, v, o| i.get_boolean(v, o),
            |x| x != 0,
            |_| false,
        )
    }
}

/// `fmi3GetString`: the pointers stay valid until the same variable is read again, or the
/// instance is freed.
pub unsafe fn get_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        get_values::<M, fmi3String, StrPtr>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3GetString",
            VarType::String,
            |i, v, o| {
                // StrPtr is a transparent wrapper of fmi2String (= fmi3String).
                let mut raw: Vec<fmi2String> = vec![std::ptr::null(); o.len()];
                i.get_string(v, &mut raw)?;
                for (o, r) in o.iter_mut().zip(raw) {
                    *o = StrPtr(r);
                }
                Ok(())
            },
            |x| x.0,
            |_| std::ptr::null(),
        )
    }
}

/// A C string pointer with a `Default` (NULL), for [`get_values`].
#[derive(Clone, Copy)]
struct StrPtr(fmi2String);

impl Default for StrPtr {
    fn default() -> Self {
        StrPtr(std::ptr::null())
    }
}

/// The common part of the typed setters: state, pointers, counts, types (`time` cannot be set),
/// then `write` with the per-type value references and the values. All-or-nothing.
#[allow(clippy::too_many_arguments)]
unsafe fn set_values<M: Model, T: Copy>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const T,
    n_values: usize,
    function: &'static str,
    t: VarType,
    write: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> Result<(), String>,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.allowed(function, mask::SET).map_err(refused)?;
            let vrs = slice_in(vr, nvr, function, "valueReferences").map_err(refused)?;
            scalar_count::<M>(function, nvr, n_values)?;
            let vals = slice_in(values, n_values, function, "values").map_err(refused)?;
            let local = local_vrs(inst, function, t, vrs)?;
            let per_type = local
                .iter()
                .map(|l| {
                    l.ok_or_else(|| {
                        refused(format!(
                            "{function}: `time` (value reference 0) is the independent variable; \
                             it cannot be set"
                        ))
                    })
                })
                .collect::<R<Vec<u32>>>()?;
            write(inst, &per_type, vals).map_err(refused)?;
            Ok(fmi3OK)
        })
    }
}

/// `fmi3SetFloat64`.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        set_values::<M, f64>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3SetFloat64",
            VarType::Real,
            |i, v, x| i.set_real(v, x),
        )
    }
}

/// `fmi3SetInt32`.
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        set_values::<M, i32>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3SetInt32",
            VarType::Integer,
            |i, v, x| i.set_integer(v, x),
        )
    }
}

/// `fmi3SetBoolean`: the `bool` array is read as bytes; only 0 and 1 are accepted.
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const u8,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        set_values::<M, u8>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3SetBoolean",
            VarType::Boolean,
            |i, v, x| {
                if let Some(k) = x.iter().position(|&b| b > 1) {
                    return Err(format!(
                        "fmi3SetBoolean: values[{k}] is the byte {}, neither false (0) nor true (1)",
                        x[k]
                    ));
                }
                let b: Vec<fmi2Boolean> = x.iter().map(|&b| fmi2Boolean::from(b)).collect();
                i.set_boolean(v, &b)
            },
        )
    }
}

/// `fmi3SetString`.
pub unsafe fn set_string<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        set_values::<M, fmi3String>(
            c,
            vr,
            nvr,
            values,
            n_values,
            "fmi3SetString",
            VarType::String,
            |i, v, x| {
                // SAFETY: each is NULL or a NUL-terminated string (FMI contract).
                let owned: Vec<Option<String>> =
                    x.iter().map(|&p| c_str(p).map(str::to_string)).collect();
                i.set_string(v, &owned)
            },
        )
    }
}

/// The typed calls of types no variable has (Float32, Int8, UInt8, Int16, UInt16, UInt32,
/// Int64, UInt64, Binary, Clock): allowed in the states of their kind, and with no value
/// references they do nothing; any value reference is refused, naming what it is.
pub unsafe fn no_such_type<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    function: &'static str,
    type_label: &'static str,
    state_mask: u32,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            inst.allowed(function, state_mask).map_err(refused)?;
            let vrs = slice_in(vr, nvr, function, "valueReferences").map_err(refused)?;
            if let Some(&v) = vrs.first() {
                return Err(refused(format!(
                    "{function}: {} has no {type_label} variables; value reference {v} is {}",
                    M::IDENTIFIER,
                    what_is(inst.table(), v)
                )));
            }
            Ok(fmi3OK)
        })
    }
}

/// `fmi3GetNumberOfVariableDependencies`: for an output, the number of inputs it depends on
/// directly (those of `ModelStructure`); refused for other value references.
pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: fmi3Instance,
    vr: fmi3ValueReference,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi3GetNumberOfVariableDependencies";
            inst.allowed(F, mask::FMU_STATE).map_err(refused)?;
            let deps = output_dependencies::<M>(inst, F, vr)?;
            let out = slice_out(n, 1, F, "nDependencies").map_err(refused)?;
            out[0] = deps.len();
            Ok(fmi3OK)
        })
    }
}

fn output_dependencies<M: Model>(inst: &Instance<M>, function: &str, vr: u32) -> R<Vec<u32>> {
    match variable(inst.table(), vr) {
        Some(v) if v.causality == modeldescription::Causality::Output => Ok(v
            .step_dependencies
            .iter()
            .map(|&i| super::value_reference(i))
            .collect()),
        _ => Err(refused(format!(
            "{function}: value reference {vr} is {}, not an output (dependencies are given for \
             outputs)",
            what_is(inst.table(), vr)
        ))),
    }
}

/// `fmi3GetVariableDependencies`: the inputs an output depends on, all of kind `dependent`
/// (scalars: element indices 0).
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_variable_dependencies<M: Model>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    element_indices_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_indices_of_independents: *mut usize,
    kinds: *mut fmi3DependencyKind,
    n: usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi3GetVariableDependencies";
            inst.allowed(F, mask::FMU_STATE).map_err(refused)?;
            let deps = output_dependencies::<M>(inst, F, dependent)?;
            if n != deps.len() {
                return Err(refused(format!(
                    "{F}: nDependencies = {n}, but `{}` has {} (fmi3GetNumberOfVariableDependencies)",
                    what_is(inst.table(), dependent),
                    deps.len()
                )));
            }
            let e1 = slice_out(
                element_indices_of_dependent,
                n,
                F,
                "elementIndicesOfDependent",
            )
            .map_err(refused)?;
            let ind = slice_out(independents, n, F, "independents").map_err(refused)?;
            let e2 = slice_out(
                element_indices_of_independents,
                n,
                F,
                "elementIndicesOfIndependents",
            )
            .map_err(refused)?;
            let k = slice_out(kinds, n, F, "dependencyKinds").map_err(refused)?;
            for (i, d) in deps.iter().enumerate() {
                e1[i] = 0;
                ind[i] = *d;
                e2[i] = 0;
                k[i] = fmi3Dependent;
            }
            Ok(fmi3OK)
        })
    }
}

/// `fmi3GetFMUState`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: module contract; the same opaque pointer types as FMI 2.0.
    unsafe { crate::ffi::get_fmu_state::<M>(c, s) }
}

/// `fmi3SetFMUState`.
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::set_fmu_state::<M>(c, s) }
}

/// `fmi3FreeFMUState`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::free_fmu_state::<M>(c, s) }
}

/// `fmi3SerializedFMUStateSize`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    s: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::serialized_fmu_state_size::<M>(c, s, size) }
}

/// `fmi3SerializeFMUState` (the same bytes as `fmi2SerializeFMUstate`).
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    s: fmi3FMUState,
    data: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: module contract; fmi3Byte (u8) and fmi2Byte (char) have one layout.
    unsafe { crate::ffi::serialize_fmu_state::<M>(c, s, data as *mut fmi2_sys::fmi2Byte, size) }
}

/// `fmi3DeserializeFMUState`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    data: *const fmi3Byte,
    size: usize,
    s: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: module contract; as above.
    unsafe { crate::ffi::deserialize_fmu_state::<M>(c, data as *const fmi2_sys::fmi2Byte, size, s) }
}

/// A call this FMU does not support: refused with `why` (after the state check of `state_mask`).
pub unsafe fn unsupported<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    state_mask: u32,
    why: &'static str,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe { crate::ffi::unsupported::<M>(c, function, state_mask, why) }
}

/// `fmi3DoStep`: no early return (`earlyReturn = false`), no event mode
/// (`eventHandlingNeeded = false`), `lastSuccessfulTime` = the FMU's time after the call. A model
/// that asks to stop: `fmi3Warning`, `terminateSimulation = true`, the step done. A discarded
/// step: `fmi3Discard`, `terminateSimulation = true` (this FMU cannot redo it unless an FMU state
/// is restored), the time unchanged.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_fmu_state_prior: u8,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    // SAFETY: module contract.
    unsafe {
        with::<M>(c, |inst| {
            const F: &str = "fmi3DoStep";
            let ev =
                slice_out(event_handling_needed, 1, F, "eventHandlingNeeded").map_err(refused)?;
            let term =
                slice_out(terminate_simulation, 1, F, "terminateSimulation").map_err(refused)?;
            let early = slice_out(early_return, 1, F, "earlyReturn").map_err(refused)?;
            let last =
                slice_out(last_successful_time, 1, F, "lastSuccessfulTime").map_err(refused)?;
            let r = inst.do_step(t, h);
            let (status, stop, message) = match r {
                Ok(()) => (fmi3OK, false, None),
                Err((s, m)) if s == fmi2Discard && inst.terminated_by_model().is_some() => {
                    (fmi3Warning, true, Some(m))
                }
                Err((s, m)) if s == fmi2Discard => (fmi3Discard, true, Some(m)),
                Err(e) => return Err(e),
            };
            ev[0] = false;
            term[0] = stop;
            early[0] = false;
            last[0] = inst.time();
            match message {
                Some(m) => Err((status, m)),
                None => Ok(status),
            }
        })
    }
}
