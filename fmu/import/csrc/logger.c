/* The FMI 2.0 logger callback (fmi2CallbackLogger) is C-variadic: format the message with
 * vsnprintf here and hand the finished text to Rust (amsim_fmu_import_log, which catches
 * panics and emits a tracing event). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void amsim_fmu_import_log(void *env, const char *instance, int status, const char *category,
                          const char *text);

void amsim_fmu_import_logger(void *env, const char *instance, int status, const char *category,
                             const char *message, ...) {
    char buf[1024];
    char *text = buf;
    int n;
    va_list ap;
    if (message == NULL) {
        amsim_fmu_import_log(env, instance, status, category, "");
        return;
    }
    va_start(ap, message);
    n = vsnprintf(buf, sizeof buf, message, ap);
    va_end(ap);
    if (n < 0) {
        /* A bad format: pass the format itself. */
        amsim_fmu_import_log(env, instance, status, category, message);
        return;
    }
    if ((size_t)n >= sizeof buf) {
        char *big = malloc((size_t)n + 1);
        if (big != NULL) {
            va_start(ap, message);
            vsnprintf(big, (size_t)n + 1, message, ap);
            va_end(ap);
            text = big;
        }
    }
    amsim_fmu_import_log(env, instance, status, category, text);
    if (text != buf) {
        free(text);
    }
}
