/* The variadic FMI 2.0 logger callback (stable Rust cannot define a variadic function).
 *
 * `fmi2CallbackLogger` receives a printf-style format and its arguments. This function
 * formats them into one string and hands it to the Rust sink whose address is the first
 * field of the component environment (see `runner/src/fmi2/mod.rs`, `Environment`). The
 * environment is owned by the instance wrapper and lives until after fmi2FreeInstance, so a
 * unit may call this at any time in between. */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct runner_fmi2_environment runner_fmi2_environment;

/* Must match `Environment` in mod.rs: the sink is the first field. */
struct runner_fmi2_environment {
    void (*sink)(const runner_fmi2_environment *env, int status, const char *category,
                 const char *message);
};

void runner_fmi2_logger(void *env, const char *instance_name, int status, const char *category,
                        const char *format, ...) {
    const runner_fmi2_environment *e = (const runner_fmi2_environment *)env;
    char small[512];
    char *text = small;
    char *heap = NULL;
    va_list args;
    (void)instance_name;
    if (e == NULL || e->sink == NULL) {
        return;
    }
    if (format == NULL) {
        e->sink(e, status, category, NULL);
        return;
    }
    va_start(args, format);
    {
        va_list again;
        int n;
        va_copy(again, args);
        n = vsnprintf(small, sizeof small, format, args);
        if (n < 0) {
            text = NULL; /* an encoding error in the format: the sink reports it */
        } else if ((size_t)n >= sizeof small) {
            heap = (char *)malloc((size_t)n + 1);
            if (heap != NULL && vsnprintf(heap, (size_t)n + 1, format, again) >= 0) {
                text = heap;
            } /* else: keep the truncated text */
        }
        va_end(again);
    }
    va_end(args);
    e->sink(e, status, category, text != NULL ? text : format);
    free(heap);
}
