/* A Windows FMI host for the win64 shim (run under wine): loads DIR\binaries\win64\
 * <id>.dll (the shim) beside the stand-in pythonfmu-export.dll and prints one line per
 * check ("name value"), which tests/chost/test_win64.py judges.
 * usage: win_host.exe DIR MODEL_ID GUID RESOURCE_URI */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <windows.h>

typedef void *C;
typedef unsigned int VR;
typedef void (*Logger)(void *, const char *, int, const char *, const char *, ...);
typedef struct { Logger logger; void *(*a)(size_t, size_t); void (*f)(void *); void *s; void *env; } Callbacks;

static char last[2048];
static void logger(void *env, const char *name, int status, const char *category, const char *fmt, ...)
{
    va_list ap;
    (void)env; (void)category;
    va_start(ap, fmt);
    vsnprintf(last, sizeof last, fmt, ap);
    va_end(ap);
    printf("log [%s] %d %s\n", name, status, last);
}

#define FN(type, name) type name = (type)(void *)GetProcAddress(lib, #name)
typedef C (*Inst)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef int (*Mode)(C);
typedef int (*Setup)(C, int, double, double, int, double);
typedef int (*RealIO)(C, const VR *, size_t, double *);
typedef int (*Step)(C, double, double, int);
typedef int (*State)(C, void **);
typedef int (*SetState)(C, void *);
typedef int (*Size)(C, void *, size_t *);
typedef int (*Ser)(C, void *, char *, size_t);
typedef int (*Deser)(C, const char *, size_t, void **);
typedef void (*Free)(C);
typedef int (*Count)(void);
typedef const char *(*Text)(void);

int main(int argc, char **argv)
{
    char path[2048], inner_path[2048];
    Callbacks cb = {logger, calloc, free, NULL, NULL};
    HMODULE lib, inner;
    VR vr = 0;
    double x = 0.0, nan_ = NAN, huge = 1e308;
    void *state = NULL, *back = NULL;
    char bytes[64];
    size_t size = 0;
    int round;
    C c;
    if (argc != 5) { fprintf(stderr, "usage: win_host DIR MODEL_ID GUID URI\n"); return 2; }
    snprintf(path, sizeof path, "%s\\binaries\\win64\\%s.dll", argv[1], argv[2]);
    snprintf(inner_path, sizeof inner_path, "%s\\binaries\\win64\\pythonfmu-export.dll", argv[1]);
    for (round = 0; round < 2; round++) { /* load, use, FreeLibrary, load again */
        lib = LoadLibraryA(path);
        if (lib == NULL) { printf("load_error %lu\n", (unsigned long)GetLastError()); return 2; }
        {
            FN(Inst, fmi2Instantiate); FN(Mode, fmi2EnterInitializationMode);
            FN(Mode, fmi2ExitInitializationMode); FN(Setup, fmi2SetupExperiment);
            FN(RealIO, fmi2SetReal); FN(RealIO, fmi2GetReal); FN(Step, fmi2DoStep);
            FN(State, fmi2GetFMUstate); FN(State, fmi2FreeFMUstate); FN(SetState, fmi2SetFMUstate);
            FN(Size, fmi2SerializedFMUstateSize); FN(Ser, fmi2SerializeFMUstate);
            FN(Deser, fmi2DeSerializeFMUstate); FN(Free, fmi2FreeInstance); FN(Mode, fmi2Terminate);
            Count calls, live;
            Text res;
            int before, k;
            printf("round %d\n", round);
            printf("null_uri %s\n", fmi2Instantiate("w", 1, argv[3], NULL, &cb, 0, 1) ? "instance" : "null");
            c = fmi2Instantiate("w", 1, argv[3], argv[4], &cb, 0, 1);
            printf("instance %s\n", c ? "yes" : "no");
            if (c == NULL) return 3;
            inner = GetModuleHandleA(inner_path);
            calls = (Count)(void *)GetProcAddress(inner, "standin_calls");
            live = (Count)(void *)GetProcAddress(inner, "standin_live_states");
            res = (Text)(void *)GetProcAddress(inner, "standin_resources");
            printf("resources %s\n", res());
            printf("setup %d\n", fmi2SetupExperiment(c, 0, 0, 0, 0, 0));
            printf("enter %d\n", fmi2EnterInitializationMode(c));
            printf("set_nan %d\n", fmi2SetReal(c, &vr, 1, &nan_));
            printf("exit %d\n", fmi2ExitInitializationMode(c));
            printf("step %d\n", fmi2DoStep(c, 0.0, 0.1, 1));
            printf("get %d\n", fmi2GetReal(c, &vr, 1, &x));
            printf("x %g\n", x);
            for (k = 0; k < 1000; k++)
                fmi2GetFMUstate(c, &state);
            printf("live_states_after_1000_gets %d\n", live());
            fmi2SerializedFMUstateSize(c, state, &size);
            printf("serialize %d\n", fmi2SerializeFMUstate(c, state, bytes, size));
            printf("deserialize_garbage %d\n", fmi2DeSerializeFMUstate(c, "garbage!", 8, &back));
            printf("deserialize_valid %d\n", fmi2DeSerializeFMUstate(c, bytes, size, &back));
            printf("set_state %d\n", fmi2SetFMUstate(c, back));
            printf("free_state %d\n", fmi2FreeFMUstate(c, &state));
            printf("pointer_after_free %s\n", state == NULL ? "NULL" : "dangling");
            fmi2FreeFMUstate(c, &back);
            printf("live_states_after_free %d\n", live());
            printf("set_huge %d\n", fmi2SetReal(c, &vr, 1, &huge));
            printf("step_fatal %d\n", fmi2DoStep(c, 0.1, 0.1, 1));
            before = calls();
            printf("after_fatal_get %d\n", fmi2GetReal(c, &vr, 1, &x));
            printf("after_fatal_step %d\n", fmi2DoStep(c, 0.2, 0.1, 1));
            printf("after_fatal_terminate %d\n", fmi2Terminate(c));
            printf("calls_into_inner_after_fatal %d\n", calls() - before);
            fmi2FreeInstance(c);
        }
        FreeLibrary(lib);
    }
    printf("done\n");
    return 0;
}
