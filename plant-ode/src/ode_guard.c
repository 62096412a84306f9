/* ODE's error, debug and message handlers for levelsim.
 *
 * ODE reports misuse and internal failures through dError/dDebug, which abort the process
 * after calling a user handler (they are "not supposed to return"), and warnings through
 * dMessage. levelsim installs handlers that format the message and, inside a guarded call,
 * longjmp back to that call's setjmp, which then returns -1 with the message: the run ends
 * with a named fault instead of an abort. Only C and ODE frames lie between the setjmp and the
 * longjmp (no Rust frame is skipped). After a caught error the world is left in an undefined
 * state: the Rust side marks it poisoned and never touches or frees it again.
 *
 * Outside a guarded call an error cannot be caught; the handler prints the message (as ODE
 * would) and returns, and ODE aborts as it always does. */
#include <ode/ode.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static __thread jmp_buf *levelsim_guard_env = NULL;
static __thread char levelsim_guard_msg[512];
static __thread char levelsim_last_message[512];

static void levelsim_on_error(int num, const char *msg, va_list ap)
{
    char text[400];
    vsnprintf(text, sizeof text, msg ? msg : "(no message)", ap);
    snprintf(levelsim_guard_msg, sizeof levelsim_guard_msg, "ODE error %d: %s", num, text);
    if (levelsim_guard_env) {
        longjmp(*levelsim_guard_env, 1);
    }
    fprintf(stderr, "%s\n", levelsim_guard_msg);
}

static void levelsim_on_message(int num, const char *msg, va_list ap)
{
    char text[400];
    vsnprintf(text, sizeof text, msg ? msg : "(no message)", ap);
    snprintf(levelsim_last_message, sizeof levelsim_last_message, "ODE message %d: %s", num, text);
}

void levelsim_ode_install_handlers(void)
{
    dSetErrorHandler(levelsim_on_error);
    dSetDebugHandler(levelsim_on_error);
    dSetMessageHandler(levelsim_on_message);
}

/* The last dMessage of this thread ("" if none), and clear it. */
void levelsim_ode_take_message(char *out, size_t n)
{
    snprintf(out, n, "%s", levelsim_last_message);
    levelsim_last_message[0] = '\0';
}

/* dWorldQuickStep under the guard: 0, or -1 with ODE's message in `msg`. */
int levelsim_ode_quickstep(dWorldID w, dReal h, char *msg, size_t n)
{
    jmp_buf env;
    jmp_buf *volatile prev = levelsim_guard_env;
    if (setjmp(env)) {
        levelsim_guard_env = prev;
        snprintf(msg, n, "%s", levelsim_guard_msg);
        return -1;
    }
    levelsim_guard_env = &env;
    dWorldQuickStep(w, h);
    levelsim_guard_env = prev;
    return 0;
}

/* dBodySetMass of a box/sphere mass under the guard (ODE asserts on a bad inertia). */
int levelsim_ode_set_mass(dBodyID b, int shape, dReal mass, dReal a, dReal bb, dReal c,
                          char *msg, size_t n)
{
    jmp_buf env;
    jmp_buf *volatile prev = levelsim_guard_env;
    if (setjmp(env)) {
        levelsim_guard_env = prev;
        snprintf(msg, n, "%s", levelsim_guard_msg);
        return -1;
    }
    levelsim_guard_env = &env;
    dMass m;
    dMassSetZero(&m);
    if (shape == 0) {
        dMassSetBoxTotal(&m, mass, a, bb, c);
    } else {
        dMassSetSphereTotal(&m, mass, a);
    }
    dBodySetMass(b, &m);
    levelsim_guard_env = prev;
    return 0;
}

/* dBodySetMass of a general mass (centre at the body origin; inertia I11, I22, I33, I12, I13,
 * I23) under the guard (ODE asserts on an inertia that is not positive definite). */
int levelsim_ode_set_mass_parameters(dBodyID b, dReal mass, const dReal *inertia, char *msg,
                                     size_t n)
{
    jmp_buf env;
    jmp_buf *volatile prev = levelsim_guard_env;
    if (setjmp(env)) {
        levelsim_guard_env = prev;
        snprintf(msg, n, "%s", levelsim_guard_msg);
        return -1;
    }
    levelsim_guard_env = &env;
    dMass m;
    dMassSetZero(&m);
    dMassSetParameters(&m, mass, 0, 0, 0, inertia[0], inertia[1], inertia[2], inertia[3],
                       inertia[4], inertia[5]);
    dBodySetMass(b, &m);
    levelsim_guard_env = prev;
    return 0;
}
