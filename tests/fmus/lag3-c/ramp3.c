/* Ramp3: an FMI 3.0 Co-Simulation test FMU (levelsim tests/fmus/lag3-c) for what Lag3 does
 * not have: an array output sized by a structural parameter, a Boolean array of fixed size,
 * and a stop asked for by the FMU (terminateSimulation).
 *   y[k] = (k + 1) * time (k = 0 .. n - 1, n the structural parameter, start 3);
 *   flags = [steps is odd, time >= 0.25]; steps counts the steps;
 *   the step that reaches time >= stop_at sets terminateSimulation (fmi3OK, reason logged).
 * It defines only the functions levelsim's importer resolves (not fmpy's full set). */
#include <stdlib.h>
#include <string.h>

#include "fmi3_min.h"

enum { VR_TIME, VR_N, VR_STOP_AT, VR_Y, VR_STEPS, VR_FLAGS };
#define MAX_N 8

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int state; /* 0 instantiated, 1 initialisation, 2 step, 3 terminated */
    double time, stop_at;
    uint64_t n;
    int32_t steps;
} Ramp3;

static fmi3Status fail(Ramp3 *m, const char *msg) {
    if (m && m->log) m->log(m->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update) {
    (void)name; (void)resources; (void)visible; (void)loggingOn; (void)earlyReturnAllowed;
    (void)required; (void)nRequired; (void)update;
    if (!token || strcmp(token, "{ramp3-levelsim-test}") != 0 || eventModeUsed) return NULL;
    Ramp3 *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    m->n = 3;
    m->stop_at = 0.35;
    return m;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined,
                                              double tol, double start, fmi3Boolean stopDefined,
                                              double stop) {
    Ramp3 *m = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (m->state != 0) return fail(m, "fmi3EnterInitializationMode: wrong state");
    m->state = 1;
    m->time = start;
    return fmi3OK;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Ramp3 *m = i;
    if (m->state != 1) return fail(m, "fmi3ExitInitializationMode: wrong state");
    m->state = 2;
    return fmi3OK;
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) {
    ((Ramp3 *)i)->state = 3;
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
                             fmi3Boolean *eventNeeded, fmi3Boolean *terminate,
                             fmi3Boolean *early, double *lastTime) {
    Ramp3 *m = i;
    (void)noSetPrior;
    if (m->state != 2) return fail(m, "fmi3DoStep: not in step mode");
    m->time = t + h;
    m->steps += 1;
    *eventNeeded = false;
    *early = false;
    *lastTime = m->time;
    *terminate = m->time >= m->stop_at;
    if (*terminate && m->log) m->log(m->env, fmi3OK, "logEvents", "stop_at reached");
    return fmi3OK;
}

/* Getters: arrays are flattened into values[] in the order of vr[]. */
EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 double values[], size_t nValues) {
    Ramp3 *m = i;
    size_t j = 0;
    for (size_t k = 0; k < nv; k++) {
        size_t need = vr[k] == VR_Y ? (size_t)m->n : 1;
        if (j + need > nValues) return fail(m, "fmi3GetFloat64: nValues too small");
        switch (vr[k]) {
        case VR_TIME: values[j] = m->time; break;
        case VR_STOP_AT: values[j] = m->stop_at; break;
        case VR_Y:
            for (size_t e = 0; e < need; e++) values[j + e] = (double)(e + 1) * m->time;
            break;
        default: return fail(m, "fmi3GetFloat64: not a Float64 value reference");
        }
        j += need;
    }
    return j == nValues ? fmi3OK : fail(m, "fmi3GetFloat64: nValues too large");
}

EXPORT fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 const double values[], size_t nValues) {
    Ramp3 *m = i;
    if (nv != 1 || nValues != 1 || vr[0] != VR_STOP_AT || m->state > 1)
        return fail(m, "fmi3SetFloat64: only stop_at, before initialisation ends");
    m->stop_at = values[0];
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetUInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                uint64_t values[], size_t nValues) {
    Ramp3 *m = i;
    if (nv != 1 || nValues != 1 || vr[0] != VR_N) return fail(m, "fmi3GetUInt64: only n");
    values[0] = m->n;
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetUInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                const uint64_t values[], size_t nValues) {
    Ramp3 *m = i;
    if (nv != 1 || nValues != 1 || vr[0] != VR_N || m->state != 0 || values[0] > MAX_N)
        return fail(m, "fmi3SetUInt64: only n (at most 8), when instantiated");
    m->n = values[0];
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                               int32_t values[], size_t nValues) {
    Ramp3 *m = i;
    if (nv != nValues) return fail(m, "fmi3GetInt32: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_STEPS) return fail(m, "fmi3GetInt32: only steps");
        values[k] = m->steps;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 fmi3Boolean values[], size_t nValues) {
    Ramp3 *m = i;
    if (nv != 1 || nValues != 2 || vr[0] != VR_FLAGS)
        return fail(m, "fmi3GetBoolean: only flags, both values");
    values[0] = m->steps % 2 == 1;
    values[1] = m->time >= 0.25;
    return fmi3OK;
}

/* the rest of what the importer resolves: no variable of these types */
FMI3_NONE(fmi3GetFloat32, float)
FMI3_NONE(fmi3SetFloat32, const float)
FMI3_NONE(fmi3GetInt8, int8_t)
FMI3_NONE(fmi3SetInt8, const int8_t)
FMI3_NONE(fmi3GetUInt8, uint8_t)
FMI3_NONE(fmi3SetUInt8, const uint8_t)
FMI3_NONE(fmi3GetInt16, int16_t)
FMI3_NONE(fmi3SetInt16, const int16_t)
FMI3_NONE(fmi3GetUInt16, uint16_t)
FMI3_NONE(fmi3SetUInt16, const uint16_t)
FMI3_NONE(fmi3SetInt32, const int32_t)
FMI3_NONE(fmi3GetUInt32, uint32_t)
FMI3_NONE(fmi3SetUInt32, const uint32_t)
FMI3_NONE(fmi3GetInt64, int64_t)
FMI3_NONE(fmi3SetInt64, const int64_t)
FMI3_NONE(fmi3SetBoolean, const fmi3Boolean)
FMI3_NONE(fmi3GetString, fmi3String)
FMI3_NONE(fmi3SetString, const fmi3String)
