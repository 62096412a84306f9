/* Relay64: an FMI 3.0 Co-Simulation test FMU (levelsim tests/fmus/lag3-c) for integers that a
 * double cannot hold: after step k its outputs are
 *   y = u + k (Int64; y = u in initialisation), yy = uu (UInt64; also in initialisation),
 * so a chain of them through an SSP's connections shows whether 2^53 + 1 + k arrives as itself,
 * step by step, in either exchange order.
 * It defines only the functions levelsim's importer resolves. */
#include <stdlib.h>
#include <string.h>

#include "fmi3_min.h"

enum { VR_TIME, VR_U, VR_Y, VR_UU, VR_YY };

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int state; /* 0 instantiated, 1 initialisation, 2 step, 3 terminated */
    double time;
    int64_t u, y, steps;
    uint64_t uu, yy;
} Relay64;

static fmi3Status fail(Relay64 *m, const char *msg) {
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
    if (!token || strcmp(token, "{relay64-levelsim-test}") != 0 || eventModeUsed) return NULL;
    Relay64 *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    return m;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined,
                                              double tol, double start, fmi3Boolean stopDefined,
                                              double stop) {
    Relay64 *m = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (m->state != 0) return fail(m, "fmi3EnterInitializationMode: wrong state");
    m->state = 1;
    m->time = start;
    return fmi3OK;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Relay64 *m = i;
    if (m->state != 1) return fail(m, "fmi3ExitInitializationMode: wrong state");
    m->state = 2;
    m->y = m->u;
    m->yy = m->uu;
    return fmi3OK;
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) {
    ((Relay64 *)i)->state = 3;
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
                             fmi3Boolean *eventNeeded, fmi3Boolean *terminate,
                             fmi3Boolean *early, double *lastTime) {
    Relay64 *m = i;
    (void)noSetPrior;
    if (m->state != 2) return fail(m, "fmi3DoStep: not in step mode");
    m->time = t + h;
    m->steps += 1;
    m->y = m->u + m->steps;
    m->yy = m->uu;
    *eventNeeded = false;
    *early = false;
    *terminate = false;
    *lastTime = m->time;
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 double values[], size_t nValues) {
    Relay64 *m = i;
    if (nv != nValues) return fail(m, "fmi3GetFloat64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_TIME) return fail(m, "fmi3GetFloat64: only time");
        values[k] = m->time;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                               int64_t values[], size_t nValues) {
    Relay64 *m = i;
    if (nv != nValues) return fail(m, "fmi3GetInt64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] == VR_U) values[k] = m->u;
        else if (vr[k] == VR_Y) values[k] = m->state == 1 ? m->u : m->y;
        else return fail(m, "fmi3GetInt64: only u and y");
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                               const int64_t values[], size_t nValues) {
    Relay64 *m = i;
    if (nv != nValues) return fail(m, "fmi3SetInt64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_U) return fail(m, "fmi3SetInt64: only u");
        m->u = values[k];
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetUInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                uint64_t values[], size_t nValues) {
    Relay64 *m = i;
    if (nv != nValues) return fail(m, "fmi3GetUInt64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] == VR_UU) values[k] = m->uu;
        else if (vr[k] == VR_YY) values[k] = m->state == 1 ? m->uu : m->yy;
        else return fail(m, "fmi3GetUInt64: only uu and yy");
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetUInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                const uint64_t values[], size_t nValues) {
    Relay64 *m = i;
    if (nv != nValues) return fail(m, "fmi3SetUInt64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_UU) return fail(m, "fmi3SetUInt64: only uu");
        m->uu = values[k];
    }
    return fmi3OK;
}

/* the rest of what the importer resolves: no variable of these types */
FMI3_NONE(fmi3SetFloat64, const double)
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
FMI3_NONE(fmi3GetInt32, int32_t)
FMI3_NONE(fmi3SetInt32, const int32_t)
FMI3_NONE(fmi3GetUInt32, uint32_t)
FMI3_NONE(fmi3SetUInt32, const uint32_t)
FMI3_NONE(fmi3GetBoolean, fmi3Boolean)
FMI3_NONE(fmi3SetBoolean, const fmi3Boolean)
FMI3_NONE(fmi3GetString, fmi3String)
FMI3_NONE(fmi3SetString, const fmi3String)
