/* A plain C FMI 2.0 co-simulation host: no Python in the process until the FMU's
 * status shim loads libpython (NFAD_FMU_LIBPYTHON). Loads <dir>/binaries/linux64/<id>.so
 * with dlopen, sets one Real input, steps, prints one Real output per step.
 *
 * usage: host DIR MODEL_ID GUID VR_IN VALUE VR_OUT STEPS STEP_SIZE
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_host.h"

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list args;
    (void)env;
    (void)category;
    fprintf(stderr, "[%s] status %d: ", name, status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}


#define LOAD(var, type, name)                                                    \
    type var;                                                                    \
    {                                                                            \
        void *symbol_ = dlsym(lib, name);                                        \
        if (symbol_ == NULL) { fprintf(stderr, "missing %s\n", name); return 2; } \
        memcpy(&var, &symbol_, sizeof symbol_);                                  \
    }

int main(int argc, char **argv)
{
    char path[4096], uri[4200];
    void *lib;
    fmi2Component c;
    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference vr_in, vr_out;
    fmi2Real value, out, t = 0.0, h;
    int steps, k;

    if (argc != 9) {
        fprintf(stderr, "usage: host DIR MODEL_ID GUID VR_IN VALUE VR_OUT STEPS STEP_SIZE\n");
        return 2;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
    vr_in = (fmi2ValueReference)atoi(argv[4]);
    value = atof(argv[5]);
    vr_out = (fmi2ValueReference)atoi(argv[6]);
    steps = atoi(argv[7]);
    h = atof(argv[8]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    {
        LOAD(instantiate, InstantiateFn, "fmi2Instantiate")
        LOAD(setup, SetupFn, "fmi2SetupExperiment")
        LOAD(enter, ModeFn, "fmi2EnterInitializationMode")
        LOAD(exit_, ModeFn, "fmi2ExitInitializationMode")
        LOAD(set_real, SetRealFn, "fmi2SetReal")
        LOAD(get_real, GetRealFn, "fmi2GetReal")
        LOAD(do_step, DoStepFn, "fmi2DoStep")
        LOAD(terminate, ModeFn, "fmi2Terminate")
        LOAD(free_instance, FreeFn, "fmi2FreeInstance")

        c = instantiate("c_host", 1 /* fmi2CoSimulation */, argv[3], uri, &callbacks, 0, 0);
        if (c == NULL) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }
        if (setup(c, 0, 0.0, 0.0, 0, 0.0) || enter(c) || set_real(c, &vr_in, 1, &value) || exit_(c)) {
            fprintf(stderr, "initialization failed\n");
            return 3;
        }
        for (k = 0; k < steps; k++) {
            if (do_step(c, t, h, 1)) { fprintf(stderr, "fmi2DoStep failed at t = %g\n", t); return 3; }
            t = (k + 1) * h;
            if (get_real(c, &vr_out, 1, &out)) { fprintf(stderr, "fmi2GetReal failed\n"); return 3; }
            printf("%.17g %.17g\n", t, out);
        }
        /* a refused value must come back as fmi2Error (3) through the shim */
        value = -1.0e300 * 1.0e300; /* -inf */
        printf("status_of_bad_input %d\n", set_real(c, &vr_in, 1, &value));
        terminate(c);
        free_instance(c);
    }
    dlclose(lib);
    return 0;
}
