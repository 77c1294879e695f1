/* Cost of the hot FMI calls of one FMU in a plain C host (no Python until the FMU's
 * shim finds one).  benchmarks/step_cost.py compiles and runs it.
 *
 * usage: chost_calls DIR MODEL_ID GUID N REPEATS VR_GET_REAL VR_SET_REAL VR_GET_INTEGER [PYTHON]
 *   DIR: the extracted FMU; PYTHON: code run in the FMU's interpreter after
 *   initialization (PyRun_SimpleString, with the GIL), e.g. to make the model's
 *   advance a no-op so that fmi2DoStep measures the call, not the model.
 * Prints one line per call kind: "name ns_batch1 ns_batch2 ..." (mean ns per call in
 * each batch of N calls), exit 0; 2 on a loading error, 3 if a call fails. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "../tests/chost/fmi2_host.h"

typedef int fmi2Integer;
typedef fmi2Status (*GetIntegerFn)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *format, ...)
{
    (void)env;
    if (status >= 1)
        fprintf(stderr, "[%s] %s (status %d)\n", name, category, status);
    (void)format;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts); /* CPU time: the machine may be shared */
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define SYM(var, type, name)                                                  \
    type var;                                                                 \
    do {                                                                      \
        void *p_ = dlsym(lib, name);                                          \
        if (p_ == NULL) {                                                     \
            fprintf(stderr, "no %s in %s\n", name, path);                     \
            return 2;                                                         \
        }                                                                     \
        memcpy(&var, &p_, sizeof p_);                                         \
    } while (0)

int main(int argc, char **argv)
{
    char path[4096], uri[4200];
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2ValueReference vr_get, vr_set, vr_int;
    fmi2Real x = 0.0, t = 0.0;
    fmi2Integer k = 0;
    long n, i;
    int repeats, r;
    double start;
    void *lib;

    if (argc < 9) {
        fprintf(stderr, "usage: %s DIR MODEL_ID GUID N REPEATS VR_GET_REAL VR_SET_REAL VR_GET_INTEGER "
                "[PYTHON]\n", argv[0]);
        return 2;
    }
    n = atol(argv[4]);
    repeats = atoi(argv[5]);
    vr_get = (fmi2ValueReference)atol(argv[6]);
    vr_set = (fmi2ValueReference)atol(argv[7]);
    vr_int = (fmi2ValueReference)atol(argv[8]);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    SYM(instantiate, InstantiateFn, "fmi2Instantiate");
    SYM(setup, SetupFn, "fmi2SetupExperiment");
    SYM(enter, ModeFn, "fmi2EnterInitializationMode");
    SYM(exit_, ModeFn, "fmi2ExitInitializationMode");
    SYM(get_real, GetRealFn, "fmi2GetReal");
    SYM(set_real, SetRealFn, "fmi2SetReal");
    SYM(get_integer, GetIntegerFn, "fmi2GetInteger");
    SYM(do_step, DoStepFn, "fmi2DoStep");
    SYM(terminate, ModeFn, "fmi2Terminate");
    SYM(free_instance, FreeFn, "fmi2FreeInstance");
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    c = instantiate("bench", 1, argv[3], uri, &cb, 0, 0);
    if (c == NULL)
        return 2;
    if (setup(c, 0, 0.0, 0.0, 0, 0.0) > 1 || enter(c) > 1 || exit_(c) > 1)
        return 3;
    if (argc > 9 && argv[9][0] != '\0') {
        /* Python is in the process now (the shim loaded it RTLD_GLOBAL) */
        int (*ensure)(void) = NULL, (*run)(const char *) = NULL;
        void (*release)(int) = NULL;
        void *p = dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
        memcpy(&ensure, &p, sizeof p);
        p = dlsym(RTLD_DEFAULT, "PyGILState_Release");
        memcpy(&release, &p, sizeof p);
        p = dlsym(RTLD_DEFAULT, "PyRun_SimpleString");
        memcpy(&run, &p, sizeof p);
        if (ensure == NULL || release == NULL || run == NULL) {
            fprintf(stderr, "no Python C API in the process\n");
            return 2;
        }
        {
            int g = ensure();
            int failed = run(argv[9]);
            release(g);
            if (failed)
                return 2;
        }
    }
    for (i = 0; i < n / 10; i++) /* warm-up */
        if (get_real(c, &vr_get, 1, &x) > 1)
            return 3;
#define TIME(label, call)                                                      \
    do {                                                                       \
        printf("%s", label);                                                   \
        for (r = 0; r < repeats; r++) {                                        \
            start = now();                                                     \
            for (i = 0; i < n; i++)                                            \
                if ((call) > 1)                                                \
                    return 3;                                                  \
            printf(" %.1f", (now() - start) / n * 1e9);                        \
        }                                                                      \
        printf("\n");                                                          \
    } while (0)
    TIME("fmi2GetReal", get_real(c, &vr_get, 1, &x));
    x = 0.0;
    TIME("fmi2SetReal", set_real(c, &vr_set, 1, &x));
    TIME("fmi2GetInteger", get_integer(c, &vr_int, 1, &k));
    TIME("fmi2DoStep", (t += 0.1, do_step(c, t - 0.1, 0.1, 1)));
    if (terminate(c) > 1)
        return 3;
    free_instance(c);
    return 0;
}
