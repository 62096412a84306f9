/* The FMI 2.0 logger is C-variadic, which stable Rust cannot define. This shim formats the
 * message with vsnprintf and hands the finished text to a Rust sink. No global state: the
 * componentEnvironment points at a struct whose first member is the sink. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct levelsim_log_env levelsim_log_env;
typedef void (*levelsim_log_sink)(levelsim_log_env *env, const char *instance, int status,
                                  const char *category, const char *message);
struct levelsim_log_env {
    levelsim_log_sink sink; /* first member: the rest of the struct is Rust's business */
};

void levelsim_fmi2_logger(void *env, const char *instance, int status, const char *category,
                          const char *format, ...) {
    levelsim_log_env *e = (levelsim_log_env *)env;
    if (e == NULL || e->sink == NULL) return;
    if (format == NULL) {
        e->sink(e, instance, status, category, "(NULL message)");
        return;
    }
    char stack[1024];
    va_list ap, ap2;
    va_start(ap, format);
    va_copy(ap2, ap);
    int n = vsnprintf(stack, sizeof stack, format, ap);
    va_end(ap);
    if (n < 0) {
        e->sink(e, instance, status, category, "(unformattable log message)");
    } else if ((size_t)n < sizeof stack) {
        e->sink(e, instance, status, category, stack);
    } else {
        char *heap = malloc((size_t)n + 1);
        if (heap == NULL) {
            e->sink(e, instance, status, category, stack); /* truncated */
        } else {
            vsnprintf(heap, (size_t)n + 1, format, ap2);
            e->sink(e, instance, status, category, heap);
            free(heap);
        }
    }
    va_end(ap2);
}
