/* Calls every fmi2 function of an FMU binary with bad arguments and in wrong states, then a
 * normal lifecycle. Built and run by tests/c_harness.rs (also under valgrind memcheck).
 * Usage: harness PATH/TO/Model.so GUID RESOURCE_URI   -> exit 0 if every check held. */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *C;
typedef int St;
typedef unsigned int Vr;
typedef void (*Logger)(void *, const char *, St, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*alloc)(size_t, size_t);
    void (*free)(void *);
    void (*step_finished)(void *, St);
    void *env;
} Callbacks;

static int logged = 0, failures = 0;
static void logger(void *env, const char *name, St s, const char *cat, const char *fmt, ...) {
    (void)env; (void)name; (void)s; (void)cat;
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (buf[0] != '\0') logged++;
}

#define CHECK(cond, what) do { if (!(cond)) { fprintf(stderr, "FAILED: %s\n", what); failures++; } } while (0)
#define SYM(R, name, ...) R (*name)(__VA_ARGS__) = (R (*)(__VA_ARGS__))dlsym(lib, #name); CHECK(name != NULL, "symbol " #name)
#define EXPECT_ERR(call, what) do { int before = logged; St s_ = (call); CHECK(s_ == 3, what " returns fmi2Error"); CHECK(logged > before || c == NULL, what " logs a reason"); } while (0)

int main(int argc, char **argv) {
    if (argc < 4) { fprintf(stderr, "usage: harness lib.so guid uri\n"); return 2; }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    SYM(const char *, fmi2GetTypesPlatform, void);
    SYM(const char *, fmi2GetVersion, void);
    SYM(St, fmi2SetDebugLogging, C, int, size_t, const char **);
    SYM(C, fmi2Instantiate, const char *, int, const char *, const char *, const Callbacks *, int, int);
    SYM(void, fmi2FreeInstance, C);
    SYM(St, fmi2SetupExperiment, C, int, double, double, int, double);
    SYM(St, fmi2EnterInitializationMode, C);
    SYM(St, fmi2ExitInitializationMode, C);
    SYM(St, fmi2Terminate, C);
    SYM(St, fmi2Reset, C);
    SYM(St, fmi2GetReal, C, const Vr *, size_t, double *);
    SYM(St, fmi2GetInteger, C, const Vr *, size_t, int *);
    SYM(St, fmi2GetBoolean, C, const Vr *, size_t, int *);
    SYM(St, fmi2GetString, C, const Vr *, size_t, const char **);
    SYM(St, fmi2SetReal, C, const Vr *, size_t, const double *);
    SYM(St, fmi2SetInteger, C, const Vr *, size_t, const int *);
    SYM(St, fmi2SetBoolean, C, const Vr *, size_t, const int *);
    SYM(St, fmi2SetString, C, const Vr *, size_t, const char **);
    SYM(St, fmi2GetFMUstate, C, void **);
    SYM(St, fmi2SetFMUstate, C, void *);
    SYM(St, fmi2FreeFMUstate, C, void **);
    SYM(St, fmi2SerializedFMUstateSize, C, void *, size_t *);
    SYM(St, fmi2SerializeFMUstate, C, void *, char *, size_t);
    SYM(St, fmi2DeSerializeFMUstate, C, const char *, size_t, void **);
    SYM(St, fmi2GetDirectionalDerivative, C, const Vr *, size_t, const Vr *, size_t, const double *, double *);
    SYM(St, fmi2SetRealInputDerivatives, C, const Vr *, size_t, const int *, const double *);
    SYM(St, fmi2GetRealOutputDerivatives, C, const Vr *, size_t, const int *, double *);
    SYM(St, fmi2DoStep, C, double, double, int);
    SYM(St, fmi2CancelStep, C);
    SYM(St, fmi2GetStatus, C, int, St *);
    SYM(St, fmi2GetRealStatus, C, int, double *);
    SYM(St, fmi2GetIntegerStatus, C, int, int *);
    SYM(St, fmi2GetBooleanStatus, C, int, int *);
    SYM(St, fmi2GetStringStatus, C, int, const char **);
    if (failures) return 1;

    CHECK(strcmp(fmi2GetVersion(), "2.0") == 0, "version 2.0");
    CHECK(strcmp(fmi2GetTypesPlatform(), "default") == 0, "types platform");
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    const char *guid = argv[2], *uri = argv[3];
    double x = 0; int i = 0; const char *str = NULL; void *st = NULL; size_t n = 0; Vr vr = 0;

    /* NULL component everywhere */
    C c = NULL;
    EXPECT_ERR(fmi2SetDebugLogging(c, 1, 0, NULL), "SetDebugLogging(NULL)");
    EXPECT_ERR(fmi2SetupExperiment(c, 0, 0, 0, 0, 0), "SetupExperiment(NULL)");
    EXPECT_ERR(fmi2EnterInitializationMode(c), "Enter(NULL)");
    EXPECT_ERR(fmi2ExitInitializationMode(c), "Exit(NULL)");
    EXPECT_ERR(fmi2Terminate(c), "Terminate(NULL)");
    EXPECT_ERR(fmi2Reset(c), "Reset(NULL)");
    EXPECT_ERR(fmi2GetReal(c, &vr, 1, &x), "GetReal(NULL)");
    EXPECT_ERR(fmi2GetInteger(c, &vr, 1, &i), "GetInteger(NULL)");
    EXPECT_ERR(fmi2GetBoolean(c, &vr, 1, &i), "GetBoolean(NULL)");
    EXPECT_ERR(fmi2GetString(c, &vr, 1, &str), "GetString(NULL)");
    EXPECT_ERR(fmi2SetReal(c, &vr, 1, &x), "SetReal(NULL)");
    EXPECT_ERR(fmi2SetInteger(c, &vr, 1, &i), "SetInteger(NULL)");
    EXPECT_ERR(fmi2SetBoolean(c, &vr, 1, &i), "SetBoolean(NULL)");
    EXPECT_ERR(fmi2SetString(c, &vr, 1, &str), "SetString(NULL)");
    EXPECT_ERR(fmi2GetFMUstate(c, &st), "GetFMUstate(NULL)");
    EXPECT_ERR(fmi2SetFMUstate(c, st), "SetFMUstate(NULL)");
    EXPECT_ERR(fmi2FreeFMUstate(c, &st), "FreeFMUstate(NULL)");
    EXPECT_ERR(fmi2SerializedFMUstateSize(c, st, &n), "SerializedSize(NULL)");
    EXPECT_ERR(fmi2SerializeFMUstate(c, st, NULL, 0), "Serialize(NULL)");
    EXPECT_ERR(fmi2DeSerializeFMUstate(c, NULL, 0, &st), "DeSerialize(NULL)");
    EXPECT_ERR(fmi2GetDirectionalDerivative(c, NULL, 0, NULL, 0, NULL, NULL), "DirDer(NULL)");
    EXPECT_ERR(fmi2SetRealInputDerivatives(c, NULL, 0, NULL, NULL), "SetInDer(NULL)");
    EXPECT_ERR(fmi2GetRealOutputDerivatives(c, NULL, 0, NULL, NULL), "GetOutDer(NULL)");
    EXPECT_ERR(fmi2DoStep(c, 0, 0.001, 1), "DoStep(NULL)");
    EXPECT_ERR(fmi2CancelStep(c), "CancelStep(NULL)");
    EXPECT_ERR(fmi2GetStatus(c, 0, &i), "GetStatus(NULL)");
    EXPECT_ERR(fmi2GetRealStatus(c, 2, &x), "GetRealStatus(NULL)");
    EXPECT_ERR(fmi2GetIntegerStatus(c, 0, &i), "GetIntegerStatus(NULL)");
    EXPECT_ERR(fmi2GetBooleanStatus(c, 3, &i), "GetBooleanStatus(NULL)");
    EXPECT_ERR(fmi2GetStringStatus(c, 1, &str), "GetStringStatus(NULL)");
    fmi2FreeInstance(NULL);

    /* instantiate refusals */
    CHECK(fmi2Instantiate("x", 1, "{wrong}", uri, &cb, 0, 0) == NULL, "wrong GUID refused");
    CHECK(fmi2Instantiate("x", 0, guid, uri, &cb, 0, 0) == NULL, "Model Exchange refused");
    CHECK(fmi2Instantiate(NULL, 1, guid, uri, &cb, 0, 0) == NULL, "NULL name refused");
    CHECK(fmi2Instantiate("x", 1, guid, uri, NULL, 0, 0) == NULL, "NULL callbacks refused");

    c = fmi2Instantiate("harness", 1, guid, uri, &cb, 0, 0);
    CHECK(c != NULL, "instantiate");
    if (!c) return 1;
    /* wrong states, bad pointers and counts */
    EXPECT_ERR(fmi2DoStep(c, 0, 0.001, 1), "DoStep before init");
    EXPECT_ERR(fmi2GetReal(c, &vr, 1, &x), "GetReal in Instantiated");
    EXPECT_ERR(fmi2ExitInitializationMode(c), "Exit before Enter");
    EXPECT_ERR(fmi2SetReal(c, NULL, 3, &x), "SetReal NULL vr");
    EXPECT_ERR(fmi2SetReal(c, &vr, 1, NULL), "SetReal NULL value");
    EXPECT_ERR(fmi2GetReal(c, &vr, (size_t)-1, &x), "GetReal huge count");
    Vr bad = 123456;
    double nan = NAN, inf = INFINITY;
    EXPECT_ERR(fmi2SetReal(c, &bad, 1, &x), "SetReal unknown vr");
    CHECK(fmi2SetupExperiment(c, 0, 0, 0, 1, 1.0) == 0, "setup");
    CHECK(fmi2EnterInitializationMode(c) == 0, "enter");
    CHECK(fmi2ExitInitializationMode(c) == 0, "exit");
    Vr in = 0; /* robot_x is vr 0: a fixed parameter */
    EXPECT_ERR(fmi2SetReal(c, &in, 1, &x), "SetReal fixed parameter after init");
    for (Vr v = 0; v < 64; v++) { /* try NaN and inf on every Real: never accepted */
        if (fmi2SetReal(c, &v, 1, &nan) != 3) { CHECK(0, "NaN accepted"); }
        if (fmi2SetReal(c, &v, 1, &inf) != 3) { CHECK(0, "inf accepted"); }
    }
    EXPECT_ERR(fmi2DoStep(c, 0.5, 0.001, 1), "DoStep wrong time");
    EXPECT_ERR(fmi2DoStep(c, 0, -1, 1), "DoStep negative h");
    EXPECT_ERR(fmi2DoStep(c, 0, 5.0, 1), "DoStep past stop time");
    EXPECT_ERR(fmi2CancelStep(c), "CancelStep");
    EXPECT_ERR(fmi2DeSerializeFMUstate(c, "garbage", 7, &st), "DeSerialize garbage");
    double t = 0;
    for (int k = 0; k < 500; k++) { CHECK(fmi2DoStep(c, t, 0.001, 1) == 0, "step"); t += 0.001; }
    /* FMU state round trip with serialisation */
    CHECK(fmi2GetFMUstate(c, &st) == 0, "get state");
    CHECK(fmi2SerializedFMUstateSize(c, st, &n) == 0 && n > 0, "state size");
    char *buf = malloc(n);
    CHECK(fmi2SerializeFMUstate(c, st, buf, n) == 0, "serialize");
    void *st2 = NULL;
    CHECK(fmi2DeSerializeFMUstate(c, buf, n, &st2) == 0, "deserialize");
    CHECK(fmi2SetFMUstate(c, st2) == 0, "set state");
    CHECK(fmi2FreeFMUstate(c, &st) == 0 && fmi2FreeFMUstate(c, &st2) == 0, "free states");
    free(buf);
    const char *cat = "logEvents";
    CHECK(fmi2SetDebugLogging(c, 1, 1, &cat) == 0, "debug logging");
    CHECK(fmi2Terminate(c) == 0, "terminate");
    CHECK(fmi2Reset(c) == 0, "reset");
    fmi2FreeInstance(c);
    dlclose(lib);
    if (failures) { fprintf(stderr, "%d checks failed\n", failures); return 1; }
    printf("harness: all checks held (%d messages logged)\n", logged);
    return 0;
}
