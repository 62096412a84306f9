/* Lag3: an FMI 3.0 Co-Simulation test FMU (levelsim tests/fmus/lag3-c).
 * dx/dt = (u - x) / tau, stepped exactly for u held over the step:
 *   x(t + h) = u + (x - u) * exp(-h / tau),  x(0) = x0;
 * n counts the steps, x32 is x as a float.
 * The FMI 3 declarations are in fmi3_min.h (by hand, shared with ramp3.c). */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_min.h"

enum { VR_TIME, VR_U, VR_TAU, VR_X0, VR_X, VR_N, VR_X32 };
typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED } State;

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    State state;
    double time, u, tau, x0, x;
    uint32_t n;
} Lag3;

static fmi3Status fail(Lag3 *m, const char *msg) {
    if (m && m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n,
                                      const fmi3String c[]) {
    (void)i; (void)on; (void)n; (void)c;
    return fmi3OK;
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    (void)name; (void)resources; (void)visible; (void)loggingOn; (void)earlyReturnAllowed;
    (void)required; (void)nRequired; (void)update;
    if (!token || strcmp(token, "{6c1e0f9a-lag3-levelsim-test}") != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "wrong instantiationToken");
        return NULL;
    }
    if (eventModeUsed) {
        if (log) log(env, fmi3Error, "logStatusError", "Lag3 has no event mode");
        return NULL;
    }
    Lag3 *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    m->tau = 0.5;
    return m;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined,
                                              double tol, double start, fmi3Boolean stopDefined,
                                              double stop) {
    Lag3 *m = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (m->state != INSTANTIATED) return fail(m, "fmi3EnterInitializationMode: wrong state");
    m->state = INITIALIZATION;
    m->time = start;
    return fmi3OK;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Lag3 *m = i;
    if (m->state != INITIALIZATION) return fail(m, "fmi3ExitInitializationMode: wrong state");
    if (!(m->tau > 0)) return fail(m, "tau must be > 0");
    m->x = m->x0;
    m->n = 0;
    m->state = STEP;
    return fmi3OK;
}

EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance i) {
    return fail(i, "fmi3EnterEventMode: Lag3 has no event mode");
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) {
    ((Lag3 *)i)->state = TERMINATED;
    return fmi3OK;
}

EXPORT fmi3Status fmi3Reset(fmi3Instance i) {
    Lag3 *m = i;
    m->state = INSTANTIATED;
    m->u = 0; m->tau = 0.5; m->x0 = 0; m->x = 0; m->n = 0; m->time = 0;
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
                             fmi3Boolean *eventNeeded, fmi3Boolean *terminate,
                             fmi3Boolean *early, double *lastTime) {
    Lag3 *m = i;
    (void)noSetPrior;
    if (m->state != STEP) return fail(m, "fmi3DoStep: not in step mode");
    if (!(h > 0)) return fail(m, "fmi3DoStep: the step must be > 0");
    m->x = m->u + (m->x - m->u) * exp(-h / m->tau);
    m->n += 1;
    m->time = t + h;
    *eventNeeded = false;
    *terminate = false;
    *early = false;
    *lastTime = m->time;
    return fmi3OK;
}

/* getters and setters: scalars only (nValues == nValueReferences) */
#define CHECK_N() if (nv != nValues) return fail(m, "nValues != nValueReferences")

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 double values[], size_t nValues) {
    Lag3 *m = i;
    CHECK_N();
    for (size_t k = 0; k < nv; k++) {
        switch (vr[k]) {
        case VR_TIME: values[k] = m->time; break;
        case VR_U: values[k] = m->u; break;
        case VR_TAU: values[k] = m->tau; break;
        case VR_X0: values[k] = m->x0; break;
        case VR_X: values[k] = m->x; break;
        default: return fail(m, "fmi3GetFloat64: not a Float64 value reference");
        }
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 const double values[], size_t nValues) {
    Lag3 *m = i;
    CHECK_N();
    for (size_t k = 0; k < nv; k++) {
        switch (vr[k]) {
        case VR_U: m->u = values[k]; break;
        case VR_TAU:
        case VR_X0:
            if (m->state != INSTANTIATED && m->state != INITIALIZATION)
                return fail(m, "fmi3SetFloat64: tau and x0 are fixed after initialization");
            if (vr[k] == VR_TAU) m->tau = values[k]; else m->x0 = values[k];
            break;
        default: return fail(m, "fmi3SetFloat64: not a settable Float64 value reference");
        }
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFloat32(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 float values[], size_t nValues) {
    Lag3 *m = i;
    CHECK_N();
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_X32) return fail(m, "fmi3GetFloat32: not a Float32 value reference");
        values[k] = (float)m->x;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetUInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                uint32_t values[], size_t nValues) {
    Lag3 *m = i;
    CHECK_N();
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_N) return fail(m, "fmi3GetUInt32: not a UInt32 value reference");
        values[k] = m->n;
    }
    return fmi3OK;
}

/* the types Lag3 has no variables of: any value reference is an error */
FMI3_NONE(fmi3SetFloat32, const float)
FMI3_NONE(fmi3SetUInt32, const uint32_t)
FMI3_NONE(fmi3GetInt8, int8_t)
FMI3_NONE(fmi3SetInt8, const int8_t)
FMI3_NONE(fmi3GetUInt8, uint8_t)
FMI3_NONE(fmi3SetUInt8, const uint8_t)
FMI3_NONE(fmi3GetInt16, int16_t)
FMI3_NONE(fmi3SetInt16, const int16_t)
FMI3_NONE(fmi3GetUInt16, uint16_t)
FMI3_NONE(fmi3SetUInt16, const uint16_t)
FMI3_NONE(fmi3GetInt32, int32_t)
FMI3_NONE(fmi3SetInt32, const int32_t)
FMI3_NONE(fmi3GetInt64, int64_t)
FMI3_NONE(fmi3SetInt64, const int64_t)
FMI3_NONE(fmi3GetUInt64, uint64_t)
FMI3_NONE(fmi3SetUInt64, const uint64_t)
FMI3_NONE(fmi3GetBoolean, fmi3Boolean)
FMI3_NONE(fmi3SetBoolean, const fmi3Boolean)
FMI3_NONE(fmi3GetString, fmi3String)
FMI3_NONE(fmi3SetString, const fmi3String)

/* The rest of the FMI 3 functions, which a tool may resolve at load time (fmpy does): Lag3
 * offers none of them (no Model Exchange, Scheduled Execution, clocks, binaries, states,
 * derivatives or event mode). Each is declared with its first parameter only: it never reads
 * the others, which the x86-64 System V calling convention makes harmless to pass. */
#define REFUSED(name)                                                                       \
    EXPORT fmi3Status name(fmi3Instance i) { return fail(i, #name ": not supported by Lag3"); }
EXPORT fmi3Instance fmi3InstantiateModelExchange(void) { return NULL; }
EXPORT fmi3Instance fmi3InstantiateScheduledExecution(void) { return NULL; }
REFUSED(fmi3GetBinary)
REFUSED(fmi3SetBinary)
REFUSED(fmi3GetClock)
REFUSED(fmi3SetClock)
REFUSED(fmi3GetNumberOfVariableDependencies)
REFUSED(fmi3GetVariableDependencies)
REFUSED(fmi3GetFMUState)
REFUSED(fmi3SetFMUState)
REFUSED(fmi3FreeFMUState)
REFUSED(fmi3SerializedFMUStateSize)
REFUSED(fmi3SerializeFMUState)
REFUSED(fmi3DeserializeFMUState)
REFUSED(fmi3GetDirectionalDerivative)
REFUSED(fmi3GetAdjointDerivative)
REFUSED(fmi3EnterConfigurationMode)
REFUSED(fmi3ExitConfigurationMode)
REFUSED(fmi3GetIntervalDecimal)
REFUSED(fmi3GetIntervalFraction)
REFUSED(fmi3GetShiftDecimal)
REFUSED(fmi3GetShiftFraction)
REFUSED(fmi3SetIntervalDecimal)
REFUSED(fmi3SetIntervalFraction)
REFUSED(fmi3SetShiftDecimal)
REFUSED(fmi3SetShiftFraction)
REFUSED(fmi3EvaluateDiscreteStates)
REFUSED(fmi3UpdateDiscreteStates)
REFUSED(fmi3EnterContinuousTimeMode)
REFUSED(fmi3CompletedIntegratorStep)
REFUSED(fmi3SetTime)
REFUSED(fmi3SetContinuousStates)
REFUSED(fmi3GetContinuousStateDerivatives)
REFUSED(fmi3GetEventIndicators)
REFUSED(fmi3GetContinuousStates)
REFUSED(fmi3GetNominalsOfContinuousStates)
REFUSED(fmi3GetNumberOfEventIndicators)
REFUSED(fmi3GetNumberOfContinuousStates)
REFUSED(fmi3EnterStepMode)
REFUSED(fmi3GetOutputDerivatives)
REFUSED(fmi3ActivateModelPartition)
