/* A stand-in for pythonfmu's pythonfmu-export.dll (which imports python3.dll; no
 * Windows CPython exists on this machine, fmi-pitfalls item 29), to test the win64
 * shim under wine.  It behaves as pythonfmu 0.7.0 does where the shim relies on it:
 * an error is only *logged* (status OK returned), a raised exception is fmi2Fatal,
 * log messages are printf-unsafe text with '%' escaped as '%%', a state is an opaque
 * heap object.  Real input vr 0: "fatal" when > 1e300, refused (logged error) if NaN.
 * standin_calls() counts calls that reached it; standin_live_states() the states alive;
 * standin_resources() the resource path it was given. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __declspec(dllexport)
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct { Logger logger; void *a, *f, *s; void *env; } Callbacks;
typedef struct { const Callbacks *cb; char name[64]; double x; } Inst;

static int calls, live_states;
static char resources[2048];
EXPORT int standin_calls(void) { return calls; }
EXPORT int standin_live_states(void) { return live_states; }
EXPORT const char *standin_resources(void) { return resources; }

EXPORT fmi2Component fmi2Instantiate(const char *name, int type, const char *guid, const char *res,
                                     const Callbacks *cb, int visible, int logging)
{
    Inst *i = calloc(1, sizeof *i);
    (void)type; (void)guid; (void)visible; (void)logging;
    calls++;
    snprintf(resources, sizeof resources, "%s", res);
    i->cb = cb;
    snprintf(i->name, sizeof i->name, "%s", name);
    cb->logger(cb->env, name, 0, "", "instantiated, 100%% stand-in");
    return i;
}
EXPORT void fmi2FreeInstance(fmi2Component c) { calls++; free(c); }
EXPORT int fmi2SetDebugLogging(fmi2Component c, int on, size_t n, const char *const *cat)
{ (void)c; (void)on; (void)n; (void)cat; calls++; return 0; }
EXPORT int fmi2SetupExperiment(fmi2Component c, int a, double b, double d, int e, double f)
{ (void)c; (void)a; (void)b; (void)d; (void)e; (void)f; calls++; return 0; }
EXPORT int fmi2EnterInitializationMode(fmi2Component c) { (void)c; calls++; return 0; }
EXPORT int fmi2ExitInitializationMode(fmi2Component c) { (void)c; calls++; return 0; }
EXPORT int fmi2Terminate(fmi2Component c) { (void)c; calls++; return 0; }
EXPORT int fmi2Reset(fmi2Component c) { (void)c; calls++; return 0; }
EXPORT int fmi2GetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, double *v)
{ size_t k; calls++; for (k = 0; k < n; k++) v[k] = vr[k] == 0 ? ((Inst *)c)->x : 0.0; return 0; }
EXPORT int fmi2SetReal(fmi2Component c, const fmi2ValueReference *vr, size_t n, const double *v)
{
    Inst *i = c;
    size_t k;
    calls++;
    for (k = 0; k < n; k++) {
        if (isnan(v[k])) { /* pythonfmu: a logged error, status OK */
            i->cb->logger(i->cb->env, i->name, 3, "", "refused x = nan (100%% sure, %%s stays text)");
            return 0;
        }
        if (vr[k] == 0) i->x = v[k];
    }
    return 0;
}
#define STUB(fn, ...) EXPORT int fn(__VA_ARGS__) { calls++; return 0; }
STUB(fmi2GetInteger, fmi2Component c, const fmi2ValueReference *vr, size_t n, int *v)
STUB(fmi2GetBoolean, fmi2Component c, const fmi2ValueReference *vr, size_t n, int *v)
STUB(fmi2GetString, fmi2Component c, const fmi2ValueReference *vr, size_t n, const char **v)
STUB(fmi2SetInteger, fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *v)
STUB(fmi2SetBoolean, fmi2Component c, const fmi2ValueReference *vr, size_t n, const int *v)
STUB(fmi2SetString, fmi2Component c, const fmi2ValueReference *vr, size_t n, const char *const *v)
EXPORT int fmi2DoStep(fmi2Component c, double t, double h, int no)
{
    Inst *i = c;
    (void)t; (void)h; (void)no;
    calls++;
    if (i->x > 1e300) { /* pythonfmu: an exception in do_step */
        i->cb->logger(i->cb->env, i->name, 4, "", "Fatal py exception encountered: %s %s %s");
        return 4;
    }
    i->x += 1.0;
    return 0;
}
EXPORT int fmi2GetFMUstate(fmi2Component c, void **s)
{ (void)c; calls++; *s = malloc(16); live_states++; return 0; } /* overwrites, as pythonfmu */
EXPORT int fmi2SetFMUstate(fmi2Component c, void *s) { (void)c; (void)s; calls++; return 0; }
EXPORT int fmi2FreeFMUstate(fmi2Component c, void **s)
{ (void)c; calls++; if (*s) { free(*s); live_states--; } return 0; } /* leaves *s, as pythonfmu */
EXPORT int fmi2SerializedFMUstateSize(fmi2Component c, void *s, size_t *n)
{ (void)c; (void)s; calls++; *n = 5; return 0; }
EXPORT int fmi2SerializeFMUstate(fmi2Component c, void *s, char *b, size_t n)
{ (void)c; (void)s; calls++; memcpy(b, "state", n < 5 ? n : 5); return 0; }
EXPORT int fmi2DeSerializeFMUstate(fmi2Component c, const char *b, size_t n, void **s)
{
    (void)c; calls++;
    if (n != 5 || memcmp(b, "state", 5) != 0) return 4; /* pythonfmu: json.loads raises -> Fatal */
    *s = malloc(16); live_states++;
    return 0;
}
STUB(fmi2GetDirectionalDerivative, fmi2Component c, const fmi2ValueReference *a, size_t b,
     const fmi2ValueReference *d, size_t e, const double *f, double *g)
STUB(fmi2SetRealInputDerivatives, fmi2Component c, const fmi2ValueReference *a, size_t b,
     const int *d, const double *e)
STUB(fmi2GetRealOutputDerivatives, fmi2Component c, const fmi2ValueReference *a, size_t b,
     const int *d, double *e)
STUB(fmi2CancelStep, fmi2Component c)
STUB(fmi2GetStatus, fmi2Component c, int k, int *v)
STUB(fmi2GetRealStatus, fmi2Component c, int k, double *v)
STUB(fmi2GetIntegerStatus, fmi2Component c, int k, int *v)
STUB(fmi2GetBooleanStatus, fmi2Component c, int k, int *v)
STUB(fmi2GetStringStatus, fmi2Component c, int k, const char **v)
