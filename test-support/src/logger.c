/* The tests' fmi2CallbackLogger, in C because it is C-variadic (stable Rust
 * cannot define a variadic function): it formats the message with vsnprintf,
 * as a printf-formatting importer does, and hands the text to the Rust side
 * (fmu_test_support_record in harness/fmi2/log.rs), which records it. */

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void fmu_test_support_record(void *env, const char *instance, int status, const char *category,
                             const char *format, const char *text);

/* Whether `format` holds a conversion other than "%%". This workspace's FMUs
 * pass no arguments (they escape '%' instead), so such a format is a bug of
 * the FMU, and formatting it would read arguments that are not there: it is
 * recorded unformatted (text NULL). */
static int needs_arguments(const char *format) {
    for (const char *p = format; *p != '\0'; ++p) {
        if (*p == '%' && *++p != '%') {
            return 1;
        }
    }
    return 0;
}

/* fmi2CallbackLogger (fmi2FunctionTypes.h); the enum fmi2Status is an int. */
void fmu_test_support_logger(void *env, const char *instance, int status, const char *category,
                             const char *message, ...) {
    char *text = NULL;
    if (message != NULL && !needs_arguments(message)) {
        va_list args, again;
        va_start(args, message);
        va_copy(again, args);
        int n = vsnprintf(NULL, 0, message, args);
        text = n < 0 ? NULL : malloc((size_t)n + 1);
        if (text != NULL) {
            vsnprintf(text, (size_t)n + 1, message, again);
        }
        va_end(again);
        va_end(args);
    }
    fmu_test_support_record(env, instance, status, category, message, text);
    free(text);
}
