/* TeamPlane: a centralised team leveler, an FMI 3.0 Co-Simulation test FMU in C (levelsim
 * tests/fmus/lag3-c) for `controller.topology = "team"`: one instance for up to 8 robots, its
 * own names and units (piston lengths in millimetres), written from the paper's plane law the
 * way a user with a controller of their own would write it.
 *
 * Every `period` seconds (the IMU's rate):
 *   start-up: each target ramps from the length measured at the first update to `mean` at
 *     `ramp` m/s; once every target is there and every piston within 2 mm of it, `ready`
 *     (one flag for the team) turns true and leveling starts, for all robots at once;
 *   leveling: with the tilt error (roll, pitch) scaled down to at most `max_err` rad,
 *     T_i += gain * (pitch * (x_i - xc) - roll * (y_i - yc)), clamped to [0, stroke], where
 *     (xc, yc) is the centroid of the team's supports, computed here from px{i}, py{i}.
 * Every step, while leveling, a load term (hybrid force control) moves an offset o_i of each
 * target at kload * (share_i - load_i), |o_i| <= 0.05 m; and every step a PID on each piston:
 *   F_i = bias_i + kp (T_i + o_i - L_i) - kd v_i + I_i,  dI_i/dt = ki (T_i + o_i - L_i),
 * the integral and the force clamped to +-fmax (the integral held while the force saturates
 * in the error's direction).
 * It defines only the functions levelsim's importer resolves. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_min.h"

#define MAX_N 8

/* value references: scalars first, then per robot i (0-based) a block of ROBOT_VRS */
enum {
    VR_TIME, VR_N, VR_ROLL, VR_PITCH, VR_READY, VR_KP, VR_KI, VR_KD, VR_FMAX, VR_GAIN,
    VR_MEAN, VR_STROKE, VR_PERIOD, VR_RAMP, VR_KLOAD, VR_MAX_ERR, VR_ROBOT0 = 100
};
enum { R_Z, R_ZDOT, R_LOAD, R_F, R_ZREF, R_SAT, R_PX, R_PY, R_SHARE, R_BIAS, ROBOT_VRS = 10 };

typedef struct {
    double z, zdot, load;          /* inputs: mm, mm/s, N */
    double px, py, share, bias;    /* parameters: m, m, N, N */
    double target, offset, integral, force;
    int saturated;
} Robot;

typedef struct {
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int state; /* 0 instantiated, 1 initialisation, 2 step, 3 terminated */
    double time, roll, pitch;
    double kp, ki, kd, fmax, gain, mean, stroke, period, ramp, kload, max_err;
    int32_t n;
    int phase; /* 0 no update yet, 1 start-up, 2 leveling */
    double next_update;
    Robot r[MAX_N];
} Team;

static fmi3Status fail(Team *m, const char *msg) {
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
    if (!token || strcmp(token, "{teamplane-levelsim-test}") != 0 || eventModeUsed) return NULL;
    Team *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->env = env;
    m->log = log;
    m->n = 3;
    m->kp = 4000; m->ki = 20000; m->kd = 200; m->fmax = 200; m->gain = 1;
    m->mean = 0.125; m->stroke = 0.25; m->period = 0.02; m->ramp = 0.05;
    return m;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined,
                                              double tol, double start, fmi3Boolean stopDefined,
                                              double stop) {
    Team *m = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (m->state != 0) return fail(m, "fmi3EnterInitializationMode: wrong state");
    m->state = 1;
    m->time = start;
    return fmi3OK;
}

/* The PID of every piston on the present targets (forces in N). */
static void forces(Team *m, double h) {
    for (int k = 0; k < m->n; k++) {
        Robot *r = &m->r[k];
        double e = r->target + r->offset - r->z / 1000.0;
        double without_i = m->kp * e - m->kd * r->zdot / 1000.0 + r->bias;
        double integral = fmin(fmax(r->integral + m->ki * e * h, -m->fmax), m->fmax);
        double out = without_i + integral;
        int pushing_out = (out > m->fmax && e > 0) || (out < -m->fmax && e < 0);
        if (!pushing_out) r->integral = integral;
        double raw = without_i + r->integral;
        r->force = fmin(fmax(raw, -m->fmax), m->fmax);
    }
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Team *m = i;
    if (m->state != 1) return fail(m, "fmi3ExitInitializationMode: wrong state");
    if (m->n < 1 || m->n > MAX_N) return fail(m, "n must be 1 to 8");
    if (!(m->period > 0) || !(m->stroke > 0)) return fail(m, "period and stroke must be > 0");
    for (int k = 0; k < m->n; k++) m->r[k].target = m->r[k].z / 1000.0;
    m->state = 2;
    forces(m, 0.0);
    return fmi3OK;
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) {
    ((Team *)i)->state = 3;
    return fmi3OK;
}

static double clamp(double x, double lo, double hi) { return fmin(fmax(x, lo), hi); }

/* One update of the plane law (every `period`). */
static void update(Team *m) {
    if (m->phase == 0) {
        for (int k = 0; k < m->n; k++) m->r[k].target = m->r[k].z / 1000.0;
        m->phase = 1;
    }
    if (m->phase == 1) {
        int there = 1;
        double stepm = m->ramp * m->period;
        for (int k = 0; k < m->n; k++) {
            Robot *r = &m->r[k];
            double d = m->mean - r->target;
            r->target += clamp(d, -stepm, stepm);
            if (r->target != m->mean || fabs(r->z / 1000.0 - m->mean) > 0.002) there = 0;
        }
        if (there) m->phase = 2;
        return;
    }
    double er = m->roll, ep = m->pitch, size = hypot(er, ep);
    if (m->max_err > 0 && size > m->max_err) {
        er *= m->max_err / size;
        ep *= m->max_err / size;
    }
    double xc = 0, yc = 0;
    for (int k = 0; k < m->n; k++) {
        xc += m->r[k].px / m->n;
        yc += m->r[k].py / m->n;
    }
    for (int k = 0; k < m->n; k++) {
        Robot *r = &m->r[k];
        double t = r->target + m->gain * (ep * (r->px - xc) - er * (r->py - yc));
        r->saturated = t < 0 || t > m->stroke;
        r->target = clamp(t, 0, m->stroke);
    }
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, double t, double h, fmi3Boolean noSetPrior,
                             fmi3Boolean *eventNeeded, fmi3Boolean *terminate,
                             fmi3Boolean *early, double *lastTime) {
    Team *m = i;
    (void)noSetPrior;
    if (m->state != 2) return fail(m, "fmi3DoStep: not in step mode");
    if (m->phase == 0 || t >= m->next_update - 1e-9 * m->period) {
        update(m);
        m->next_update = fmax(m->next_update, t) + m->period;
    }
    if (m->phase == 2 && m->kload > 0) {
        for (int k = 0; k < m->n; k++) {
            Robot *r = &m->r[k];
            double o = clamp(r->offset + m->kload * (r->share - r->load) * h, -0.05, 0.05);
            r->offset = clamp(r->target + o, 0, m->stroke) - r->target;
        }
    }
    forces(m, h);
    m->time = t + h;
    *eventNeeded = false;
    *early = false;
    *terminate = false;
    *lastTime = m->time;
    return fmi3OK;
}

/* a robot's variable: its block and slot, or NULL */
static double *robot_real(Team *m, fmi3ValueReference vr, int *slot) {
    if (vr < VR_ROBOT0 || vr >= VR_ROBOT0 + MAX_N * ROBOT_VRS) return NULL;
    Robot *r = &m->r[(vr - VR_ROBOT0) / ROBOT_VRS];
    *slot = (int)((vr - VR_ROBOT0) % ROBOT_VRS);
    switch (*slot) {
    case R_Z: return &r->z;
    case R_ZDOT: return &r->zdot;
    case R_LOAD: return &r->load;
    case R_F: return &r->force;
    case R_PX: return &r->px;
    case R_PY: return &r->py;
    case R_SHARE: return &r->share;
    case R_BIAS: return &r->bias;
    default: return NULL;
    }
}

static double *scalar_real(Team *m, fmi3ValueReference vr) {
    switch (vr) {
    case VR_TIME: return &m->time;
    case VR_ROLL: return &m->roll;
    case VR_PITCH: return &m->pitch;
    case VR_KP: return &m->kp;
    case VR_KI: return &m->ki;
    case VR_KD: return &m->kd;
    case VR_FMAX: return &m->fmax;
    case VR_GAIN: return &m->gain;
    case VR_MEAN: return &m->mean;
    case VR_STROKE: return &m->stroke;
    case VR_PERIOD: return &m->period;
    case VR_RAMP: return &m->ramp;
    case VR_KLOAD: return &m->kload;
    case VR_MAX_ERR: return &m->max_err;
    default: return NULL;
    }
}

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 double values[], size_t nValues) {
    Team *m = i;
    if (nv != nValues) return fail(m, "fmi3GetFloat64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        int slot = -1;
        double *p = scalar_real(m, vr[k]);
        if (!p) p = robot_real(m, vr[k], &slot);
        if (p) {
            values[k] = *p;
        } else if (slot == R_ZREF) {
            Robot *r = &m->r[(vr[k] - VR_ROBOT0) / ROBOT_VRS];
            values[k] = (r->target + r->offset) * 1000.0;
        } else {
            return fail(m, "fmi3GetFloat64: not a Float64 value reference");
        }
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 const double values[], size_t nValues) {
    Team *m = i;
    if (nv != nValues) return fail(m, "fmi3SetFloat64: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        int slot = -1;
        int input = vr[k] == VR_ROLL || vr[k] == VR_PITCH;
        double *p = scalar_real(m, vr[k]);
        if (!p) {
            p = robot_real(m, vr[k], &slot);
            input = slot == R_Z || slot == R_ZDOT || slot == R_LOAD;
            if (slot == R_F) p = NULL;
        }
        if (!p || vr[k] == VR_TIME) return fail(m, "fmi3SetFloat64: not a settable Float64");
        if (!input && m->state > 1) return fail(m, "fmi3SetFloat64: a parameter after initialisation");
        *p = values[k];
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                               int32_t values[], size_t nValues) {
    Team *m = i;
    if (nv != nValues) return fail(m, "fmi3GetInt32: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] != VR_N) return fail(m, "fmi3GetInt32: only n");
        values[k] = m->n;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                               const int32_t values[], size_t nValues) {
    Team *m = i;
    if (nv != 1 || nValues != 1 || vr[0] != VR_N || m->state > 1 || values[0] < 1 ||
        values[0] > MAX_N)
        return fail(m, "fmi3SetInt32: only n (1 to 8), before initialisation ends");
    m->n = values[0];
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nv,
                                 fmi3Boolean values[], size_t nValues) {
    Team *m = i;
    if (nv != nValues) return fail(m, "fmi3GetBoolean: nValues != nValueReferences");
    for (size_t k = 0; k < nv; k++) {
        if (vr[k] == VR_READY) {
            values[k] = m->phase == 2;
        } else if (vr[k] >= VR_ROBOT0 && vr[k] < VR_ROBOT0 + MAX_N * ROBOT_VRS &&
                   (vr[k] - VR_ROBOT0) % ROBOT_VRS == R_SAT) {
            values[k] = m->r[(vr[k] - VR_ROBOT0) / ROBOT_VRS].saturated;
        } else {
            return fail(m, "fmi3GetBoolean: not a Boolean value reference");
        }
    }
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
FMI3_NONE(fmi3GetUInt32, uint32_t)
FMI3_NONE(fmi3SetUInt32, const uint32_t)
FMI3_NONE(fmi3GetInt64, int64_t)
FMI3_NONE(fmi3SetInt64, const int64_t)
FMI3_NONE(fmi3GetUInt64, uint64_t)
FMI3_NONE(fmi3SetUInt64, const uint64_t)
FMI3_NONE(fmi3SetBoolean, const fmi3Boolean)
FMI3_NONE(fmi3GetString, fmi3String)
FMI3_NONE(fmi3SetString, const fmi3String)
