/* The FMI 3.0 declarations the test FMUs in this folder use, written by hand from
 * fmi3PlatformTypes.h and fmi3FunctionTypes.h (only what they use). */
#ifndef FMI3_MIN_H
#define FMI3_MIN_H
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef uint32_t fmi3ValueReference;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, double, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean *, double *);

#define EXPORT __attribute__((visibility("default")))

/* A getter or setter of a type the FMU has no variable of: any value reference is an error
 * (`fail` is the including file's). */
#define FMI3_NONE(name, T)                                                                  \
    EXPORT fmi3Status name(fmi3Instance i, const fmi3ValueReference vr[], size_t nv, T v[], \
                           size_t n) {                                                      \
        (void)vr; (void)v; (void)n;                                                         \
        return nv == 0 ? fmi3OK : fail(i, #name ": no variable of this type");              \
    }
#endif
