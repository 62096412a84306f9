//! The FMI 2.0 Co-Simulation states as bits, and per function the mask of states it may be
//! called in.

/// States of the FMI 2.0 CS state machine, as bits so that a set of states is a mask.
pub mod state {
    /// After `fmi2Instantiate` (or `fmi2Reset`).
    pub const INSTANTIATED: u32 = 1 << 0;
    /// Between enter and exit initialisation mode.
    pub const INITIALIZATION: u32 = 1 << 1;
    /// Ready for `fmi2DoStep`.
    pub const STEP_COMPLETE: u32 = 1 << 2;
    /// `fmi2DoStep` returned `fmi2Discard`.
    pub const STEP_FAILED: u32 = 1 << 3;
    /// A step was cancelled (never happens here: no asynchronous steps).
    pub const STEP_CANCELED: u32 = 1 << 4;
    /// After `fmi2Terminate`.
    pub const TERMINATED: u32 = 1 << 5;
    /// After a model error.
    pub const ERROR: u32 = 1 << 6;
    /// After a fatal error.
    pub const FATAL: u32 = 1 << 7;

    /// Name of a single state.
    pub fn name(s: u32) -> &'static str {
        match s {
            INSTANTIATED => "Instantiated",
            INITIALIZATION => "InitializationMode",
            STEP_COMPLETE => "StepComplete",
            STEP_FAILED => "StepFailed",
            STEP_CANCELED => "StepCanceled",
            TERMINATED => "Terminated",
            ERROR => "Error",
            FATAL => "Fatal",
            _ => "?",
        }
    }

    /// Names of the states in a mask.
    pub fn names(mask: u32) -> String {
        let v: Vec<_> = (0..8)
            .map(|b| 1u32 << b)
            .filter(|b| mask & b != 0)
            .map(name)
            .collect();
        if v.is_empty() {
            "no state of this FMU".into()
        } else {
            v.join(", ")
        }
    }
}

/// Per-function masks of the states a function may be called in (FMI 2.0.4, section 4.2.4).
pub mod mask {
    use super::state::*;
    /// Every state but `Fatal`.
    pub const ANY_BUT_FATAL: u32 = INSTANTIATED
        | INITIALIZATION
        | STEP_COMPLETE
        | STEP_FAILED
        | STEP_CANCELED
        | TERMINATED
        | ERROR;
    /// `fmi2SetDebugLogging`.
    pub const SET_DEBUG_LOGGING: u32 = ANY_BUT_FATAL;
    /// `fmi2SetupExperiment`.
    pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
    /// `fmi2EnterInitializationMode`.
    pub const ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
    /// `fmi2ExitInitializationMode`.
    pub const EXIT_INITIALIZATION_MODE: u32 = INITIALIZATION;
    /// `fmi2Terminate`.
    pub const TERMINATE: u32 = STEP_COMPLETE | STEP_FAILED;
    /// `fmi2Reset`.
    pub const RESET: u32 = ANY_BUT_FATAL;
    /// `fmi2Get*`.
    pub const GET: u32 =
        INITIALIZATION | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    /// `fmi2Set*` (further limited per variable).
    pub const SET: u32 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE;
    /// `fmi2Get/Set/FreeFMUstate`, `fmi2(De)SerializeFMUstate`, `fmi2SerializedFMUstateSize`.
    pub const FMU_STATE: u32 = ANY_BUT_FATAL;
    /// `fmi2GetDirectionalDerivative`.
    pub const DIRECTIONAL_DERIVATIVE: u32 = GET;
    /// `fmi2SetRealInputDerivatives`.
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE;
    /// `fmi2GetRealOutputDerivatives`.
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
    /// `fmi2DoStep`.
    pub const DO_STEP: u32 = STEP_COMPLETE;
    /// `fmi2CancelStep`: only while an asynchronous step is pending, which never happens here.
    pub const CANCEL_STEP: u32 = 0;
    /// `fmi2Get*Status`.
    pub const GET_STATUS: u32 = STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED;
}
