/*
 * status_shim.c - FMI 2.0 co-simulation status/logging shim for pythonfmu FMUs.
 *
 * This library is installed as binaries/linux64/<modelIdentifier>.so of a
 * pythonfmu 0.7.0 FMU.  The original pythonfmu binary is renamed to
 * binaries/linux64/pythonfmu-export.so (same directory); the shim loads it with
 * dlopen(RTLD_NOW | RTLD_LOCAL) and forwards every fmi2* call to it, fixing:
 *
 *  1. status mapping: the worst status *logged* during a call (>= fmi2Warning)
 *     raises the status returned by that call, so a Python slave that logs an
 *     fmi2Error makes the call return fmi2Error.
 *  2. logging: the inner is always instantiated with loggingOn = fmi2True and
 *     the shim's own logger; messages are treated as literal text ('%%' is
 *     unescaped to '%'), never as a printf format, and are passed to the host
 *     as ("%s", message).  Messages with status >= fmi2Warning always reach the
 *     host; fmi2OK messages only if the host enabled logging.
 *  3. use-after-free after fmi2Fatal: once the inner returned fmi2Fatal the
 *     instance is "dead": every further call (except fmi2FreeInstance) is
 *     refused with fmi2Error and never reaches the inner.
 *
 * Build:
 *   gcc -shared -fPIC -O2 -Wall -Wextra -fvisibility=hidden \
 *       -o <modelIdentifier>.so status_shim.c -ldl -lpthread
 *
 * Only the fmi2* functions are exported (visibility "default"); everything
 * else is hidden so nothing of the shim interposes on the inner library.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------- */
/* Minimal FMI 2.0 type definitions (ABI compatible with fmi2TypesPlatform.h  */
/* / fmi2FunctionTypes.h, "default" platform).                               */
/* ------------------------------------------------------------------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

#define fmi2True 1
#define fmi2False 0

typedef enum {
    fmi2OK,
    fmi2Warning,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2Pending
} fmi2Status;

typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String,
                                   fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define SHIM_EXPORT __attribute__((visibility("default")))
#define SHIM_INNER_NAME "pythonfmu-export.so"
#define SHIM_LIBPYTHON_ENV "NFAD_FMU_LIBPYTHON"
#define SHIM_LIBPYTHON_FILE "libpython.txt"
#define SHIM_DEAD_MSG \
    "instance is dead after an earlier fatal error; no further calls are made into it"

/* ------------------------------------------------------------------------- */
/* Inner library function table                                              */
/* ------------------------------------------------------------------------- */
typedef struct {
    fmi2Status (*SetDebugLogging)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                  fmi2Boolean, fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*Reset)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*GetString)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[]);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
    fmi2Status (*SetString)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2String[]);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
    fmi2Status (*GetDirectionalDerivative)(fmi2Component, const fmi2ValueReference[], size_t,
                                           const fmi2ValueReference[], size_t,
                                           const fmi2Real[], fmi2Real[]);
    fmi2Status (*SetRealInputDerivatives)(fmi2Component, const fmi2ValueReference[], size_t,
                                          const fmi2Integer[], const fmi2Real[]);
    fmi2Status (*GetRealOutputDerivatives)(fmi2Component, const fmi2ValueReference[], size_t,
                                           const fmi2Integer[], fmi2Real[]);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*CancelStep)(fmi2Component);
    fmi2Status (*GetStatus)(fmi2Component, const fmi2StatusKind, fmi2Status *);
    fmi2Status (*GetRealStatus)(fmi2Component, const fmi2StatusKind, fmi2Real *);
    fmi2Status (*GetIntegerStatus)(fmi2Component, const fmi2StatusKind, fmi2Integer *);
    fmi2Status (*GetBooleanStatus)(fmi2Component, const fmi2StatusKind, fmi2Boolean *);
    fmi2Status (*GetStringStatus)(fmi2Component, const fmi2StatusKind, fmi2String *);
} InnerApi;

/* The only globals: the loaded inner library (handle + resolved functions),
 * its load error text, and how many instances use it; all under g_lock.
 *
 * The inner is dlclose'd when its last instance is freed. It must not stay
 * loaded until the process exits: its destructor (pythonfmu's
 * finalizePythonInterpreter) would then run after a Python host has
 * finalized its interpreter, and corrupts the heap ("corrupted
 * double-linked list", measured in 3 of 12 fmpy runs). Plain pythonfmu is
 * unloaded by the host's dlclose at fmi2FreeInstance; this keeps that
 * timing. After an instance died (fmi2Fatal) the inner is never unloaded. */
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static void *g_inner_handle = NULL;
static InnerApi g_inner;
static int g_inner_ok = 0;
static int g_live_instances = 0;
static int g_keep_loaded = 0;
static char g_load_error[4096];

/* ------------------------------------------------------------------------- */
/* Per-instance state                                                        */
/* ------------------------------------------------------------------------- */
typedef struct {
    fmi2Component inner;          /* the pythonfmu component                  */
    fmi2CallbackFunctions host;   /* copy of the host's callbacks             */
    fmi2CallbackFunctions own;    /* callbacks given to the inner; the inner  */
                                  /* keeps a pointer to it, so it lives here  */
    int host_logging_on;          /* host loggingOn / SetDebugLogging flag    */
    fmi2Status worst;             /* worst status logged during current call  */
    int dead;                     /* no more calls into the inner             */
    int inner_fatal;              /* inner returned fmi2Fatal: never free it  */
    char *name;                   /* instance name                            */
} ShimInstance;

static const char *status_category(fmi2Status s)
{
    switch (s) {
    case fmi2OK: return "logAll";
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

/* Deliver a literal message to the host logger (never as a format). */
static void host_log(const fmi2CallbackFunctions *host, fmi2String instanceName,
                     fmi2Status status, fmi2String category, const char *message)
{
    if (host == NULL || host->logger == NULL)
        return;
    if (category == NULL || category[0] == '\0')
        category = status_category(status);
    host->logger(host->componentEnvironment, instanceName ? instanceName : "",
                 status, category, "%s", message ? message : "");
}

/* A message generated by the shim itself (always reported if >= warning). */
static void shim_log(ShimInstance *s, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void shim_log(ShimInstance *s, fmi2Status status, const char *fmt, ...)
{
    char buf[1536];
    va_list ap;
    if (status < fmi2Warning && !s->host_logging_on)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(&s->host, s->name, status, NULL, buf);
}

/* Logger handed to the inner.  pythonfmu passes unescaped text as the
 * "format" (no arguments), so the format is NOT interpreted: it is taken as
 * the literal message, with '%%' unescaped to '%' (the Python side escapes). */
static void shim_logger(fmi2ComponentEnvironment env, fmi2String instanceName,
                        fmi2Status status, fmi2String category, fmi2String message, ...)
{
    ShimInstance *s = (ShimInstance *)env;
    char stackbuf[512];
    char *text = stackbuf;
    size_t len, i, j;

    if (s == NULL)
        return;
    if ((int)status > (int)s->worst && status != fmi2Pending)
        s->worst = status;
    if (status < fmi2Warning && !s->host_logging_on)
        return;

    if (message == NULL)
        message = "";
    len = strlen(message);
    if (len >= sizeof stackbuf) {
        text = (char *)malloc(len + 1);
        if (text == NULL) {
            host_log(&s->host, s->name, status, category, message);
            return;
        }
    }
    for (i = 0, j = 0; i < len; ++i) {
        text[j++] = message[i];
        if (message[i] == '%' && message[i + 1] == '%')
            ++i; /* "%%" -> "%" */
    }
    text[j] = '\0';

    host_log(&s->host, s->name ? s->name : instanceName, status, category, text);
    if (text != stackbuf)
        free(text);
}

/* ------------------------------------------------------------------------- */
/* Loading the inner library                                                 */
/* ------------------------------------------------------------------------- */
static void shim_anchor(void) {}

/* Directory of this shared object, with trailing '/', or "" if unknown. */
static void own_dir(char *out, size_t n)
{
    Dl_info info;
    const char *slash;
    size_t len;
    out[0] = '\0';
    if (dladdr((void *)&shim_anchor, &info) == 0 || info.dli_fname == NULL)
        return;
    slash = strrchr(info.dli_fname, '/');
    if (slash == NULL)
        return;
    len = (size_t)(slash - info.dli_fname) + 1;
    if (len >= n)
        return;
    memcpy(out, info.dli_fname, len);
    out[len] = '\0';
}

/* Optional: make libpython globally available for non-Python hosts. */
static void maybe_load_libpython(const char *dir)
{
    char name[1024];
    char path[2048];
    const char *env;

    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL)
        return; /* running inside a Python interpreter already */

    name[0] = '\0';
    env = getenv(SHIM_LIBPYTHON_ENV);
    if (env != NULL && env[0] != '\0') {
        snprintf(name, sizeof name, "%s", env);
    } else {
        FILE *f;
        snprintf(path, sizeof path, "%s%s", dir, SHIM_LIBPYTHON_FILE);
        f = fopen(path, "r");
        if (f != NULL) {
            if (fgets(name, sizeof name, f) == NULL)
                name[0] = '\0';
            fclose(f);
        }
        name[strcspn(name, "\r\n")] = '\0';
    }
    if (name[0] == '\0')
        return;
    /* absolute path or bare soname as given; a relative path with '/' is
     * taken relative to the shim's directory */
    if (name[0] != '/' && strchr(name, '/') != NULL)
        snprintf(path, sizeof path, "%s%s", dir, name);
    else
        snprintf(path, sizeof path, "%s", name);
    /* deliberately never dlclose'd */
    (void)dlopen(path, RTLD_NOW | RTLD_GLOBAL);
}

#define RESOLVE(field)                                                        \
    do {                                                                      \
        void *sym_ = dlsym(g_inner_handle, "fmi2" #field);                    \
        if (sym_ == NULL) {                                                   \
            snprintf(g_load_error, sizeof g_load_error,                       \
                     "symbol fmi2" #field " not found in %s", path);          \
            return;                                                           \
        }                                                                     \
        memcpy(&g_inner.field, &sym_, sizeof sym_);                           \
    } while (0)

/* The GUID this binary was built for is in guid.txt beside it (written by
 * install_shim); no file: no check (an FMU shimmed by an older build). */
static int guid_matches(const char *guid)
{
    char dir[1024], path[1200], expected[256];
    FILE *f;
    size_t len;
    own_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%sguid.txt", dir);
    f = fopen(path, "r");
    if (f == NULL)
        return 1;
    if (fgets(expected, sizeof expected, f) == NULL) {
        fclose(f);
        return 1;
    }
    fclose(f);
    len = strlen(expected);
    while (len > 0 && (expected[len - 1] == '\n' || expected[len - 1] == '\r'))
        expected[--len] = '\0';
    return guid != NULL && strcmp(guid, expected) == 0;
}

static void load_inner(void)
{
    char dir[1024];
    char path[1200];
    const char *err;

    own_dir(dir, sizeof dir);
    maybe_load_libpython(dir);
    snprintf(path, sizeof path, "%s%s", dir, SHIM_INNER_NAME);

    g_inner_handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (g_inner_handle == NULL) {
        err = dlerror();
        snprintf(g_load_error, sizeof g_load_error, "cannot load %s: %s", path,
                 err ? err : "unknown error");
        return;
    }
    RESOLVE(SetDebugLogging);
    RESOLVE(Instantiate);
    RESOLVE(FreeInstance);
    RESOLVE(SetupExperiment);
    RESOLVE(EnterInitializationMode);
    RESOLVE(ExitInitializationMode);
    RESOLVE(Terminate);
    RESOLVE(Reset);
    RESOLVE(GetReal);
    RESOLVE(GetInteger);
    RESOLVE(GetBoolean);
    RESOLVE(GetString);
    RESOLVE(SetReal);
    RESOLVE(SetInteger);
    RESOLVE(SetBoolean);
    RESOLVE(SetString);
    RESOLVE(GetFMUstate);
    RESOLVE(SetFMUstate);
    RESOLVE(FreeFMUstate);
    RESOLVE(SerializedFMUstateSize);
    RESOLVE(SerializeFMUstate);
    RESOLVE(DeSerializeFMUstate);
    RESOLVE(GetDirectionalDerivative);
    RESOLVE(SetRealInputDerivatives);
    RESOLVE(GetRealOutputDerivatives);
    RESOLVE(DoStep);
    RESOLVE(CancelStep);
    RESOLVE(GetStatus);
    RESOLVE(GetRealStatus);
    RESOLVE(GetIntegerStatus);
    RESOLVE(GetBooleanStatus);
    RESOLVE(GetStringStatus);
    g_inner_ok = 1;
}

/* Load the inner if needed and count one more user of it (caller: release). */
static int acquire_inner(void)
{
    int ok;
    pthread_mutex_lock(&g_lock);
    if (g_inner_handle == NULL) {
        g_inner_ok = 0;
        g_load_error[0] = '\0';
        load_inner();
    }
    ok = g_inner_ok;
    if (ok)
        g_live_instances++;
    pthread_mutex_unlock(&g_lock);
    return ok;
}

/* One user fewer; unload the inner when nobody uses it any more. */
static void release_inner(void)
{
    pthread_mutex_lock(&g_lock);
    if (g_live_instances > 0)
        g_live_instances--;
    if (g_live_instances == 0 && !g_keep_loaded && g_inner_handle != NULL) {
        /* Release pythonfmu's PyState (a std::thread plus its state) now, while
         * the host is alive: the library usually stays mapped after dlclose (its
         * C++ unique symbols make it NODELETE), and its static destructors then
         * ran at process exit, after a Python host had finalized its
         * interpreter: "corrupted double-linked list" in 4 of 10 runs, 0 of 22
         * with this call. In a Python host the PyState's thread has already
         * returned; this only joins it. */
        void (*finalize)(void) = NULL;
        void *symbol = dlsym(g_inner_handle, "finalizePythonInterpreter");
        memcpy(&finalize, &symbol, sizeof symbol);
        if (finalize != NULL)
            finalize();
        dlclose(g_inner_handle);
        g_inner_handle = NULL;
        g_inner_ok = 0;
        memset(&g_inner, 0, sizeof g_inner);
    }
    pthread_mutex_unlock(&g_lock);
}

/* ------------------------------------------------------------------------- */
/* Call wrapping                                                             */
/* ------------------------------------------------------------------------- */

/* Returns NULL if the call must not reach the inner (the caller then returns
 * fmi2Error); otherwise resets the per-call worst logged status. */
static ShimInstance *begin_call(fmi2Component c, const char *fn)
{
    ShimInstance *s = (ShimInstance *)c;
    if (s == NULL)
        return NULL;
    if (s->dead) {
        shim_log(s, fmi2Error, "%s: " SHIM_DEAD_MSG, fn);
        return NULL;
    }
    s->worst = fmi2OK;
    return s;
}

static fmi2Status end_call(ShimInstance *s, fmi2Status inner_status, const char *fn)
{
    fmi2Status result = inner_status;
    if (inner_status == fmi2Fatal) {
        /* pythonfmu has released the slave's Python objects: never call
         * into this component again. */
        s->inner_fatal = 1;
        s->dead = 1;
        shim_log(s, fmi2Fatal,
                 "%s: the Python slave failed fatally; the instance is dead and "
                 "no further calls are made into it", fn);
        return fmi2Fatal;
    }
    if (s->worst >= fmi2Warning && (int)s->worst > (int)result && result != fmi2Pending)
        result = s->worst;
    if (result == fmi2Fatal)
        s->dead = 1; /* fatal logged by the slave: the host must stop anyway */
    return result;
}

#define FORWARD(fn, c, ...)                                                   \
    do {                                                                      \
        ShimInstance *s_ = begin_call((c), "fmi2" #fn);                       \
        if (s_ == NULL)                                                       \
            return fmi2Error;                                                 \
        return end_call(s_, g_inner.fn(s_->inner, __VA_ARGS__), "fmi2" #fn);  \
    } while (0)

#define FORWARD0(fn, c)                                                       \
    do {                                                                      \
        ShimInstance *s_ = begin_call((c), "fmi2" #fn);                       \
        if (s_ == NULL)                                                       \
            return fmi2Error;                                                 \
        return end_call(s_, g_inner.fn(s_->inner), "fmi2" #fn);               \
    } while (0)

/* ------------------------------------------------------------------------- */
/* Exported FMI 2.0 co-simulation API                                        */
/* ------------------------------------------------------------------------- */

SHIM_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }

SHIM_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

SHIM_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                          fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions,
                                          fmi2Boolean visible, fmi2Boolean loggingOn)
{
    ShimInstance *s;
    fmi2Status failure;

    if (!guid_matches(fmuGUID)) {
        host_log(functions, instanceName, fmi2Error, "logStatusError",
                 "fmi2Instantiate: the GUID given by the host does not match this FMU's binary "
                 "(binaries/linux64/guid.txt): the modelDescription and the binary belong to "
                 "different builds");
        return NULL;
    }
    if (!acquire_inner()) {
        host_log(functions, instanceName, fmi2Fatal, NULL, g_load_error);
        return NULL;
    }
    s = (ShimInstance *)calloc(1, sizeof *s);
    if (s == NULL) {
        host_log(functions, instanceName, fmi2Fatal, NULL, "out of memory");
        release_inner();
        return NULL;
    }
    if (functions != NULL)
        s->host = *functions;
    s->host_logging_on = loggingOn ? 1 : 0;
    s->worst = fmi2OK;
    s->name = strdup(instanceName ? instanceName : "");
    s->own.logger = shim_logger;
    s->own.allocateMemory = calloc;
    s->own.freeMemory = free;
    s->own.stepFinished = NULL;
    s->own.componentEnvironment = s; /* the shim logger finds the instance */

    s->inner = g_inner.Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation,
                                   &s->own, visible, fmi2True);
    if (s->inner == NULL) {
        failure = s->worst >= fmi2Error ? s->worst : fmi2Error;
        shim_log(s, failure, "fmi2Instantiate: the Python slave could not be instantiated");
        free(s->name);
        free(s);
        release_inner();
        return NULL;
    }
    return (fmi2Component)s;
}

SHIM_EXPORT void fmi2FreeInstance(fmi2Component c)
{
    ShimInstance *s = (ShimInstance *)c;
    if (s == NULL)
        return;
    if (s->inner_fatal) {
        /* Deliberate leak: after fmi2Fatal pythonfmu has already released the
         * slave's Python objects, and its fmi2FreeInstance would touch them
         * again (use-after-free).  The inner component keeps a pointer to
         * s->own and s, so the shim struct is leaked together with it, and
         * the inner library stays loaded for good. */
        pthread_mutex_lock(&g_lock);
        g_keep_loaded = 1;
        pthread_mutex_unlock(&g_lock);
        release_inner();
        return;
    }
    s->worst = fmi2OK;
    g_inner.FreeInstance(s->inner);
    free(s->name);
    free(s);
    release_inner();
}

SHIM_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                           size_t nCategories, const fmi2String categories[])
{
    ShimInstance *s = (ShimInstance *)c;
    (void)nCategories;
    (void)categories;
    if (s == NULL)
        return fmi2Error;
    if (s->dead) {
        shim_log(s, fmi2Error, "fmi2SetDebugLogging: " SHIM_DEAD_MSG);
        return fmi2Error;
    }
    s->host_logging_on = loggingOn ? 1 : 0;
    /* the inner always logs everything; the shim filters */
    FORWARD(SetDebugLogging, c, fmi2True, 0, NULL);
}

SHIM_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                           fmi2Real tolerance, fmi2Real startTime,
                                           fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    FORWARD(SetupExperiment, c, toleranceDefined, tolerance, startTime, stopTimeDefined,
            stopTime);
}

SHIM_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    FORWARD0(EnterInitializationMode, c);
}

SHIM_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    FORWARD0(ExitInitializationMode, c);
}

SHIM_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { FORWARD0(Terminate, c); }

SHIM_EXPORT fmi2Status fmi2Reset(fmi2Component c) { FORWARD0(Reset, c); }

SHIM_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[],
                                   size_t nvr, fmi2Real value[])
{
    FORWARD(GetReal, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, fmi2Integer value[])
{
    FORWARD(GetInteger, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, fmi2Boolean value[])
{
    FORWARD(GetBoolean, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[],
                                     size_t nvr, fmi2String value[])
{
    FORWARD(GetString, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[],
                                   size_t nvr, const fmi2Real value[])
{
    FORWARD(SetReal, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, const fmi2Integer value[])
{
    FORWARD(SetInteger, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],
                                      size_t nvr, const fmi2Boolean value[])
{
    FORWARD(SetBoolean, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                                     size_t nvr, const fmi2String value[])
{
    FORWARD(SetString, c, vr, nvr, value);
}

SHIM_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FORWARD(GetFMUstate, c, FMUstate);
}

SHIM_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    FORWARD(SetFMUstate, c, FMUstate);
}

SHIM_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FORWARD(FreeFMUstate, c, FMUstate);
}

SHIM_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                  size_t *size)
{
    FORWARD(SerializedFMUstateSize, c, FMUstate, size);
}

SHIM_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                             fmi2Byte serializedState[], size_t size)
{
    FORWARD(SerializeFMUstate, c, FMUstate, serializedState, size);
}

SHIM_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c,
                                               const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *FMUstate)
{
    FORWARD(DeSerializeFMUstate, c, serializedState, size, FMUstate);
}

SHIM_EXPORT fmi2Status fmi2GetDirectionalDerivative(
    fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
    const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
    fmi2Real dvUnknown[])
{
    FORWARD(GetDirectionalDerivative, c, vUnknown_ref, nUnknown, vKnown_ref, nKnown,
            dvKnown, dvUnknown);
}

SHIM_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c,
                                                   const fmi2ValueReference vr[],
                                                   size_t nvr, const fmi2Integer order[],
                                                   const fmi2Real value[])
{
    FORWARD(SetRealInputDerivatives, c, vr, nvr, order, value);
}

SHIM_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c,
                                                    const fmi2ValueReference vr[],
                                                    size_t nvr, const fmi2Integer order[],
                                                    fmi2Real value[])
{
    FORWARD(GetRealOutputDerivatives, c, vr, nvr, order, value);
}

SHIM_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize,
                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    FORWARD(DoStep, c, currentCommunicationPoint, communicationStepSize,
            noSetFMUStatePriorToCurrentPoint);
}

SHIM_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { FORWARD0(CancelStep, c); }

SHIM_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s,
                                     fmi2Status *value)
{
    FORWARD(GetStatus, c, s, value);
}

SHIM_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s,
                                         fmi2Real *value)
{
    FORWARD(GetRealStatus, c, s, value);
}

SHIM_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Integer *value)
{
    FORWARD(GetIntegerStatus, c, s, value);
}

SHIM_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                            fmi2Boolean *value)
{
    FORWARD(GetBooleanStatus, c, s, value);
}

SHIM_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2String *value)
{
    FORWARD(GetStringStatus, c, s, value);
}
