/*
 * reenter.c: a buggy importer calling the FMU from inside its callbacks
 * (issue 17), for valgrind (scripts/hardening).
 *
 * 1. FMI 3.0's intermediate update (item 1 of the issue):
 *   instantiate Co-Simulation with the output x registered for intermediate
 *   access and an intermediate-update callback; initialize; fmi3DoStep(0,
 *   1 ms).  In the callback's first call:
 *     fmi3GetFloat64(a)    a is not registered: refused (fmi3Error);
 *     fmi3Reset            refused (not allowed in Intermediate Update Mode);
 *     fmi3FreeInstance     refused (the instance is in use): not freed;
 *     fmi3GetFloat64(x)    still allowed (the state stayed Intermediate
 *                          Update Mode): fmi3OK, finite.
 *   The outer fmi3DoStep then ends with fmi3Error (a call inside its
 *   callback was refused), the FMU as before the step and, as FMI 3.0.2
 *   (2.3.1) requires after an error in Step Mode, Terminated: fmi3DoStep is
 *   refused, fmi3GetFloat64 still reads x, fmi3Reset brings it back to
 *   Instantiated, and fmi3FreeInstance frees it.
 *
 * Before the fix the refused Get moved the instance to Terminated, which let
 * fmi3Reset (fmi3OK) and fmi3FreeInstance run inside the callback: valgrind
 * then saw the outer fmi3DoStep read and write the freed instance.
 *
 * 2. FMI 2.0's logger: while fmi2SetupExperiment logs, the logger calls
 *   fmi2GetReal(x), fmi2Reset and fmi2FreeInstance on the instance: the
 *   first two return fmi2Error, the free is ignored (a running call holds
 *   the instance, so nothing is logged either); the run then goes on
 *   (initialization, one step, fmi2GetReal) and frees the instance.
 *
 *   cc -O1 -g -Wall -Wextra -o reenter reenter.c -ldl -lm
 *   valgrind --error-exitcode=1 --leak-check=full ./reenter \
 *       target/release/libinverted_pendulum.so TOKEN GUID VR_X VR_A
 *
 * Exit 0 when every status is as above; diagnostics on stderr.  The FMI
 * types are written out here (fmi3PlatformTypes.h, fmi3FunctionTypes.h,
 * fmi2TypesPlatform.h, fmi2FunctionTypes.h).
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef const char *fmi3String;
typedef unsigned char fmi3Boolean;
typedef double fmi3Float64;
typedef unsigned int fmi3ValueReference;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
#define fmi3True 1
#define fmi3False 0

typedef void (*LogMessage)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*IntermediateUpdate)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean, fmi3Boolean,
                                   fmi3Boolean, fmi3Boolean, fmi3Boolean *, fmi3Float64 *);
typedef fmi3Instance (*InstantiateCoSimulation)(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                                fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                                const fmi3ValueReference *, size_t,
                                                fmi3InstanceEnvironment, LogMessage,
                                                IntermediateUpdate);
typedef void (*FreeInstance)(fmi3Instance);
typedef fmi3Status (*EnterInitializationMode)(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64,
                                              fmi3Boolean, fmi3Float64);
typedef fmi3Status (*Plain)(fmi3Instance);
typedef fmi3Status (*GetFloat64)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Float64 *,
                                 size_t);
typedef fmi3Status (*DoStep)(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Boolean *,
                             fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);

static struct {
    InstantiateCoSimulation instantiate;
    FreeInstance free_instance;
    EnterInitializationMode enter_init;
    Plain exit_init, reset;
    GetFloat64 get;
    DoStep do_step;
} api;

/* What the callback sees and does. */
static struct {
    fmi3Instance instance;
    fmi3ValueReference vr_x, vr_a;
    int calls, failures;
} env;

static void check(int ok, const char *what) {
    if (!ok) {
        fprintf(stderr, "FAILED: %s\n", what);
        env.failures++;
    }
}

static void log_message(fmi3InstanceEnvironment e, fmi3Status status, fmi3String category,
                        fmi3String message) {
    (void)e;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category ? category : "", message ? message : "");
}

static void intermediate_update(fmi3InstanceEnvironment e, fmi3Float64 t, fmi3Boolean set_requested,
                                fmi3Boolean get_allowed, fmi3Boolean finished,
                                fmi3Boolean can_return_early, fmi3Boolean *early_return_requested,
                                fmi3Float64 *early_return_time) {
    (void)e, (void)t, (void)set_requested, (void)get_allowed, (void)finished,
        (void)can_return_early, (void)early_return_time;
    *early_return_requested = fmi3False;
    if (env.calls++ > 0) {
        return;
    }
    fmi3Float64 v = NAN;
    check(api.get(env.instance, &env.vr_a, 1, &v, 1) == fmi3Error,
          "inside: fmi3GetFloat64 of an unregistered variable is refused");
    check(api.reset(env.instance) == fmi3Error, "inside: fmi3Reset is refused");
    api.free_instance(env.instance); /* refused: the instance is in use */
    check(api.get(env.instance, &env.vr_x, 1, &v, 1) == fmi3OK && isfinite(v),
          "inside: fmi3GetFloat64 of x still works after the refusals");
}

/* A function-pointer field of api or api2 and the symbol that fills it. */
struct binding {
    void *field;
    const char *name;
};
static void bind(void *lib, const struct binding *bindings, size_t n);

/* ---- FMI 2.0 ------------------------------------------------------------ */
typedef void *fmi2Component;
typedef int fmi2Boolean;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef void (*fmi2Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    fmi2Logger logger;
    void *(*allocate_memory)(size_t, size_t);
    void (*free_memory)(void *);
    void (*step_finished)(void *, fmi2Status);
    void *component_environment;
} fmi2CallbackFunctions;
typedef fmi2Component (*Instantiate2)(const char *, int, const char *, const char *,
                                      const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*FreeInstance2)(fmi2Component);
typedef fmi2Status (*Plain2)(fmi2Component);
typedef fmi2Status (*Setup2)(fmi2Component, fmi2Boolean, double, double, fmi2Boolean, double);
typedef fmi2Status (*GetReal2)(fmi2Component, const unsigned int *, size_t, double *);
typedef fmi2Status (*DoStep2)(fmi2Component, double, double, fmi2Boolean);

static struct {
    Instantiate2 instantiate;
    FreeInstance2 free_instance;
    Plain2 enter_init, exit_init, reset;
    Setup2 setup;
    GetReal2 get;
    DoStep2 do_step;
} api2;

static struct {
    fmi2Component component;
    int inside, reentered;
} env2;

static void logger2(void *e, const char *name, fmi2Status status, const char *category,
                    const char *message, ...) {
    (void)e, (void)name;
    fprintf(stderr, "[fmi2 %d %s] %s\n", (int)status, category ? category : "",
            message ? message : "");
    if (!env2.component || env2.inside || env2.reentered) {
        return;
    }
    env2.inside = 1;
    double v = NAN;
    check(api2.get(env2.component, &env.vr_x, 1, &v) == fmi2Error,
          "fmi2 logger: fmi2GetReal while a call holds the instance is refused");
    check(api2.reset(env2.component) == fmi2Error, "fmi2 logger: fmi2Reset is refused");
    api2.free_instance(env2.component); /* ignored: the instance is in use */
    env2.inside = 0;
    env2.reentered = 1;
}

static void fmi2_logger_reentry(void *lib, const char *guid) {
    const struct binding fmi2[] = {
        {&api2.instantiate, "fmi2Instantiate"}, {&api2.free_instance, "fmi2FreeInstance"},
        {&api2.setup, "fmi2SetupExperiment"},   {&api2.enter_init, "fmi2EnterInitializationMode"},
        {&api2.exit_init, "fmi2ExitInitializationMode"}, {&api2.reset, "fmi2Reset"},
        {&api2.get, "fmi2GetReal"},             {&api2.do_step, "fmi2DoStep"},
    };
    bind(lib, fmi2, sizeof fmi2 / sizeof *fmi2);
    fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    env2.component = api2.instantiate("reenter2", 1 /* fmi2CoSimulation */, guid, NULL,
                                      &callbacks, 0, 1);
    if (!env2.component) {
        fprintf(stderr, "fmi2Instantiate failed\n");
        exit(2);
    }
    check(api2.setup(env2.component, 0, 0.0, 0.0, 0, 0.0) == fmi2OK, "fmi2SetupExperiment");
    check(env2.reentered, "the fmi2 logger was called and re-entered");
    check(api2.enter_init(env2.component) == fmi2OK, "fmi2EnterInitializationMode");
    check(api2.exit_init(env2.component) == fmi2OK, "fmi2ExitInitializationMode");
    check(api2.do_step(env2.component, 0.0, 1e-3, 1) == fmi2OK, "fmi2DoStep");
    double x = NAN;
    check(api2.get(env2.component, &env.vr_x, 1, &x) == fmi2OK && isfinite(x), "fmi2GetReal");
    api2.free_instance(env2.component);
    env2.component = NULL;
}

/* Fills each field with its symbol, or exits naming the one missing.  The
 * copy through memcpy is how POSIX (dlsym) lets a void * become a function
 * pointer, which has the same size and representation there. */
static void bind(void *lib, const struct binding *bindings, size_t n) {
    for (size_t i = 0; i < n; i++) {
        void *p = dlsym(lib, bindings[i].name);
        if (!p) {
            fprintf(stderr, "missing symbol %s\n", bindings[i].name);
            exit(2);
        }
        memcpy(bindings[i].field, &p, sizeof p);
    }
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: reenter LIBRARY TOKEN GUID VR_X VR_A\n");
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
    const struct binding fmi3[] = {
        {&api.instantiate, "fmi3InstantiateCoSimulation"}, {&api.free_instance, "fmi3FreeInstance"},
        {&api.enter_init, "fmi3EnterInitializationMode"}, {&api.reset, "fmi3Reset"},
        {&api.exit_init, "fmi3ExitInitializationMode"},   {&api.get, "fmi3GetFloat64"},
        {&api.do_step, "fmi3DoStep"},
    };
    bind(lib, fmi3, sizeof fmi3 / sizeof *fmi3);
    env.vr_x = (fmi3ValueReference)strtoul(argv[4], NULL, 10);
    env.vr_a = (fmi3ValueReference)strtoul(argv[5], NULL, 10);

    env.instance = api.instantiate("reenter", argv[2], NULL, fmi3False, fmi3True, fmi3False,
                                   fmi3False, &env.vr_x, 1, NULL, log_message, intermediate_update);
    if (!env.instance) {
        fprintf(stderr, "instantiation failed\n");
        return 2;
    }
    check(api.enter_init(env.instance, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK,
          "fmi3EnterInitializationMode");
    check(api.exit_init(env.instance) == fmi3OK, "fmi3ExitInitializationMode");
    fmi3Float64 x0 = NAN, x = NAN;
    check(api.get(env.instance, &env.vr_x, 1, &x0, 1) == fmi3OK, "x before the step");

    fmi3Boolean event = 0, terminate = 0, early = 0;
    fmi3Float64 last = NAN;
    fmi3Status s = api.do_step(env.instance, 0.0, 1e-3, fmi3True, &event, &terminate, &early, &last);
    check(env.calls == 1, "the step ends at its first intermediate update");
    check(s == fmi3Error, "the outer fmi3DoStep ends with fmi3Error");
    check(api.get(env.instance, &env.vr_x, 1, &x, 1) == fmi3OK && x == x0,
          "after it, x is as before the step (Terminated still reads)");
    s = api.do_step(env.instance, 0.0, 1e-3, fmi3True, &event, &terminate, &early, &last);
    check(s == fmi3Error, "Terminated: fmi3DoStep is refused");
    check(api.reset(env.instance) == fmi3OK, "fmi3Reset works again outside the callback");
    api.free_instance(env.instance);
    fmi2_logger_reentry(lib, argv[3]);
    dlclose(lib);
    if (env.failures) {
        fprintf(stderr, "%d check(s) failed\n", env.failures);
        return 1;
    }
    printf("reenter: all checks passed\n");
    return 0;
}
