/*
 * status_shim.c - FMI 2.0 co-simulation shim for pythonfmu 0.7.0 FMUs.
 *
 * This library is installed as binaries/<platform>/<modelIdentifier>.{so,dll} of a
 * pythonfmu FMU.  pythonfmu's own binary is renamed pythonfmu-export.{so,dll} (same
 * directory); the shim loads it and forwards every fmi2* call to it, fixing
 * (see README.md for the measurements behind each item):
 *
 *  1. status mapping: the worst status *logged* during a call (>= fmi2Warning)
 *     raises the status returned by that call.
 *  2. logging: messages are literal text ('%%' unescaped to '%'), passed to the
 *     host as ("%s", message); >= fmi2Warning always, fmi2OK only with logging on.
 *  3. fmi2Fatal: the instance is dead, every later call returns fmi2Error and
 *     never enters Python; fmi2FreeInstance leaks the inner component.
 *  4. the interpreter's lifetime is process-wide: the shim initializes Python
 *     itself (so pythonfmu's per-library PyState never owns it) and nobody
 *     finalizes it, not even at exit; the shim is linked -z nodelete.
 *  5. Python is found without environment variables (find_python below).
 *  6. argument checks pythonfmu lacks: resource location URIs (RFC 8089), NULL
 *     name/location, non-UTF-8 strings, NULL arrays, unknown or stale FMU states,
 *     serialized states that this FMU did not write.
 *
 * Build (linux64):
 *   gcc -shared -fPIC -O2 -Wall -Wextra -fvisibility=hidden -Wl,-z,nodelete \
 *       -o <modelIdentifier>.so status_shim.c -ldl -lpthread
 * Build (win64, Debian mingw-w64):
 *   x86_64-w64-mingw32-gcc -shared -O2 -Wall -Wextra -static-libgcc \
 *       -o <modelIdentifier>.dll status_shim.c
 *
 * Only the fmi2* functions are exported; everything else is static/hidden so
 * nothing of the shim interposes on the inner library.
 */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#ifdef _WIN32
#define __USE_MINGW_ANSI_STDIO 1 /* C99 printf (%zu) in mingw-w64 */
#define SHIM_PRINTF(a, b) __attribute__((format(gnu_printf, a, b)))
#else
#define SHIM_PRINTF(a, b) __attribute__((format(printf, a, b)))
#endif
/* every path goes through snprintf into a bounded buffer: a longer path is
 * cut and then not found, which is reported; gcc's truncation warning is moot */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#define SHIM_UNUSED __attribute__((unused))
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifdef _WIN32
#include <windows.h>
#define strncasecmp _strnicmp
#define SHIM_EXPORT __declspec(dllexport)
#define SHIM_INNER_NAME "pythonfmu-export.dll"
#define SHIM_PLATFORM "win64"
#else
#include <dlfcn.h>
#include <pthread.h>
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>
#define SHIM_EXPORT __attribute__((visibility("default")))
#define SHIM_INNER_NAME "pythonfmu-export.so"
#define SHIM_PLATFORM "linux64"
#endif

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

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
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

#define SHIM_LIBPYTHON_ENV "NFAD_FMU_LIBPYTHON"
#define SHIM_LIBPYTHON_FILE "libpython.txt"
#define SHIM_DEAD_MSG \
    "instance is dead after an earlier fatal error; no further calls are made into it"
#define SHIM_NEEDS \
    "what a host machine needs is in the FMU's resources/README.md (and resources/requirements.json)"
/* Python versions the FMU can run on: the bundled Python code needs 3.11
 * (tomllib, typing); pythonfmu's binary uses the stable ABI only (45 Py*
 * symbols, checked with nm).  Tested: 3.11 (Debian bookworm 3.11.2, pyenv 3.11.7). */
#define SHIM_PY_MIN_MINOR 11
#define SHIM_PY_MAX_MINOR 14

/* ------------------------------------------------------------------------- */
/* Platform layer                                                            */
/* ------------------------------------------------------------------------- */
#ifdef _WIN32
typedef CRITICAL_SECTION shim_mutex;
static INIT_ONCE g_lock_once = INIT_ONCE_STATIC_INIT;
static shim_mutex g_lock_cs;
static BOOL CALLBACK init_lock_cb(PINIT_ONCE o, PVOID p, PVOID *c)
{
    (void)o; (void)p; (void)c;
    InitializeCriticalSection(&g_lock_cs);
    return TRUE;
}
static void lock_global(void)
{
    InitOnceExecuteOnce(&g_lock_once, init_lock_cb, NULL, NULL);
    EnterCriticalSection(&g_lock_cs);
}
static void unlock_global(void) { LeaveCriticalSection(&g_lock_cs); }
static void *lib_open(const char *path)
{
    return (void *)LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
}
static void *lib_sym(void *lib, const char *name)
{
    FARPROC p = GetProcAddress((HMODULE)lib, name);
    void *q;
    memcpy(&q, &p, sizeof q);
    return q;
}
static void lib_close(void *lib) { FreeLibrary((HMODULE)lib); }
static void lib_error(char *out, size_t n)
{
    snprintf(out, n, "Windows error %lu", (unsigned long)GetLastError());
}
#else
static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static void lock_global(void) { pthread_mutex_lock(&g_lock); }
static void unlock_global(void) { pthread_mutex_unlock(&g_lock); }
static void *lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(void *lib, const char *name) { return dlsym(lib, name); }
static void lib_close(void *lib) { dlclose(lib); }
static void lib_error(char *out, size_t n)
{
    const char *e = dlerror();
    snprintf(out, n, "%s", e ? e : "unknown error");
}
#endif

SHIM_UNUSED static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int is_dir(const char *path)
{
#ifdef _WIN32
    /* paths are UTF-8 (FMI 2.0); the narrow stat would read them as ANSI */
    wchar_t wide[4096];
    DWORD attributes;
    if (MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, wide, 4096) == 0)
        return 0;
    attributes = GetFileAttributesW(wide);
    return attributes != INVALID_FILE_ATTRIBUTES && (attributes & FILE_ATTRIBUTE_DIRECTORY);
#else
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
#endif
}

/* append to a bounded text buffer */
SHIM_UNUSED static void append(char *buf, size_t n, const char *fmt, ...) SHIM_PRINTF(3, 4);
static void append(char *buf, size_t n, const char *fmt, ...)
{
    size_t len = strlen(buf);
    va_list ap;
    if (len + 1 >= n)
        return;
    va_start(ap, fmt);
    vsnprintf(buf + len, n - len, fmt, ap);
    va_end(ap);
}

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

/* Globals of this copy of the shim (each FMU has its own copy), under the
 * global lock: the loaded inner library, its load error, its user count.
 *
 * The shim is linked -Wl,-z,nodelete (Windows: pinned), so these survive a host
 * that dlcloses and reloads the binary between two instantiations: ecos does,
 * and with the globals reset the second fmi2FreeInstance segfaulted (issue 10).
 *
 * The inner is unloaded when its last instance is freed: if it stayed loaded,
 * its static destructors ran at process exit after a Python host had
 * finalized its interpreter and corrupted the heap ("corrupted double-linked
 * list" in 4 of 10 fmpy CLI runs, 0 of 22 with the unload).  After an
 * instance died (fmi2Fatal) the inner stays loaded for good. */
static void *g_inner_handle = NULL;
static InnerApi g_inner;
static int g_inner_ok = 0;
static int g_live_instances = 0;
static int g_keep_loaded = 0;
static char g_load_error[8192];

/* ------------------------------------------------------------------------- */
/* Fast path (Linux): the hot calls straight into the slave's Python          */
/* ------------------------------------------------------------------------- */
/* pythonfmu 0.7.0's C++ layer costs about 4.7 us per call (issue 13: a Python
 * list of the value references, the slave's method looked up by name, a list
 * of the results, the log queue walked through attribute names).  For
 * fmi2GetReal/GetInteger/SetReal/SetInteger and fmi2DoStep the shim calls the
 * callables that components/fmi/fast.py prepares for each instance, with the
 * host's arrays converted to and from tuples here, and drains the slave's log
 * queue as pythonfmu does (into shim_logger: the same status mapping).  The
 * callables go through the glue's own methods (state table, value checks,
 * do_step); where the glue must do more than read or write (a refusal, initial
 * outputs, a state other than stepComplete for a set) they return None/False
 * and the call takes pythonfmu's path.  A reader that raises is retried on
 * pythonfmu's path (it changed nothing); a writer or do_step that raises
 * gives fmi2Fatal as on pythonfmu's path (the glue lets no exception out but
 * the injected fault_kind = "fatal" raises on purpose): the instance is dead.
 * Only the stable ABI is used, resolved with dlsym once Python is in the
 * process.  Windows: not compiled (no CPython to test it against here). */
typedef struct ShimPyObject PyObj; /* opaque */
typedef long shim_ssize_t;         /* Py_ssize_t on LP64 */

#ifndef _WIN32
#define SHIM_FAST 1
#endif

enum { FAST_GET_REAL, FAST_GET_INTEGER, FAST_SET_REAL, FAST_SET_INTEGER, FAST_KINDS };
#define FAST_SLOTS 8

typedef struct {
    fmi2ValueReference *vr; /* the references this callable was prepared for */
    size_t nvr;
    PyObj *fn; /* a callable, or Py_None: "take pythonfmu's path" */
    /* values read in C (Port.outputs: the attribute names, new references) or
     * inputs checked and set in C (Port.inputs: the names and declared ranges
     * lo, hi); names NULL: call fn */
    PyObj **names;
    double *lo, *hi;
} FastSlot;

typedef struct {
    int on;
    PyObj *port, *queue, *step;
    PyObj *slave, *model, *step_complete; /* what the checks in C read (Port) */
    FastSlot slots[FAST_KINDS][FAST_SLOTS];
    int next[FAST_KINDS];
    int stepped;           /* an fmi2DoStep succeeded or was discarded since instantiate/reset */
    double last_ok_end;    /* fmi2LastSuccessfulTime as those steps left it */
} FastState;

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
    uint64_t guid_hash;           /* tags serialized states of this FMU       */
    fmi2FMUstate *states;         /* FMU states handed out and not yet freed  */
    size_t n_states, cap_states;
    FastState fast;               /* the fast path's Python references        */
    int initialized;              /* fmi2ExitInitializationMode succeeded     */
                                  /* since instantiate/reset: status inquiries */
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
    SHIM_PRINTF(3, 4);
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

/* An fmi2Instantiate failure, before an instance exists. */
static void instantiate_log(const fmi2CallbackFunctions *f, fmi2String name, const char *fmt, ...)
    SHIM_PRINTF(3, 4);
static void instantiate_log(const fmi2CallbackFunctions *f, fmi2String name, const char *fmt, ...)
{
    char buf[10000];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    host_log(f, name, fmi2Error, "logStatusError", buf);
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
/* Where this library is                                                     */
/* ------------------------------------------------------------------------- */
static void shim_anchor(void) {}

/* Directory of this shared object, with trailing separator, or "" if unknown. */
static void own_dir(char *out, size_t n)
{
#ifdef _WIN32
    HMODULE self = NULL;
    char path[MAX_PATH];
    char *slash;
    DWORD len;
    out[0] = '\0';
    if (!GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS |
                                GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                            (LPCSTR)(void *)&shim_anchor, &self))
        return;
    len = GetModuleFileNameA(self, path, sizeof path);
    if (len == 0 || len >= sizeof path)
        return;
    slash = strrchr(path, '\\');
    if (strrchr(path, '/') > slash)
        slash = strrchr(path, '/');
    if (slash == NULL)
        return;
    slash[1] = '\0';
    snprintf(out, n, "%s", path);
#else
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
#endif
}

/* ------------------------------------------------------------------------- */
/* The embedded interpreter: found, loaded and initialized once per process  */
/* ------------------------------------------------------------------------- */
typedef int (*PyIntVoid)(void);
typedef void (*PyVoidInt)(int);
typedef void *(*PyPtrVoid)(void);
typedef const char *(*PyStrVoid)(void);
typedef void (*PyVoidPtr)(void *);
typedef void *(*PyDecodeLocale)(const char *, size_t *);

static int version_minor(const char *v)
{
    /* "3.11.2 (main, ...)" -> 11 */
    if (v == NULL || v[0] != '3' || v[1] != '.')
        return -1;
    return atoi(v + 2);
}

/* Initialize the interpreter if nobody did.  lib: handle whose symbols are
 * Python's (RTLD_DEFAULT when already global).  program: executable to
 * present to Python's getpath (fixes prefix and venv), or "".
 *
 * The shim, not pythonfmu, initializes: pythonfmu's PyState (one per copy of
 * its library, i.e. per FMU) finalizes the interpreter it initialized when its
 * FMU's last instance goes or its library is unloaded, which killed the other
 * FMUs of the process (issue 10: segfault in Disturbances' fmi2Terminate after
 * ShipPlant was freed) and read freed memory at exit after fmi2Fatal or with
 * instances not freed (valgrind, in finalizePythonInterpreter).  When the
 * interpreter is already initialized, PyState leaves it alone.  This
 * interpreter is never finalized: the process ends it.  Signal handlers are
 * not installed (Py_InitializeEx(0)): the host keeps its own. */
#ifndef _WIN32
/* Process-wide lock of Python's initialization.  Each FMU carries its own copy of
 * this shim (separate globals, separate mutex), so the lock is an flock of the file
 * that holds Python's code: every copy resolves the same inode.  flock is per open
 * file description, so it also excludes other descriptors of this process.
 * Measured (issue 10): ShipPlant and NfadAutopilot first instantiated at once from
 * two threads of a C host segfaulted 3 of 3 runs, both threads in Py_InitializeEx:
 * the first copy had dlopened libpython RTLD_GLOBAL, the second then found Python
 * "already in the process" and initialized it unlocked. */
static int lock_file(const char *path)
{
    int fd;
    if (path == NULL || path[0] == '\0')
        return -1;
    fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    while (flock(fd, LOCK_EX) != 0 && errno == EINTR)
        ;
    return fd;
}

/* lock the file the symbol sym lives in (libpython, or the executable when Python is
 * linked into it: dladdr then gives argv[0], possibly relative, hence /proc/self/exe) */
static int lock_python_of(void *sym)
{
    Dl_info info;
    int fd = -1;
    if (sym != NULL && dladdr(sym, &info) != 0)
        fd = lock_file(info.dli_fname);
    if (fd < 0)
        fd = lock_file("/proc/self/exe");
    return fd;
}

static void unlock_file(int fd)
{
    if (fd >= 0) {
        (void)flock(fd, LOCK_UN);
        close(fd);
    }
}
#endif

/* locked: the caller holds the lock (try_libpython takes it before its dlopen);
 * otherwise it is taken here on the file that holds Py_IsInitialized. */
static int ensure_initialized(void *lib, const char *program, int locked, char *err, size_t n)
{
    PyIntVoid is_init = NULL;
    PyVoidInt init_ex = NULL;
    PyPtrVoid save_thread = NULL;
    PyVoidPtr set_program = NULL;
    PyDecodeLocale decode = NULL;
    PyStrVoid get_version = NULL;
    void *p;
    int minor;
#ifndef _WIN32
    int fd = -1;
#endif

#define PYSYM(var, name)                                         \
    do {                                                         \
        p = lib_sym(lib, name);                                  \
        memcpy(&var, &p, sizeof p);                              \
    } while (0)
    PYSYM(is_init, "Py_IsInitialized");
    PYSYM(init_ex, "Py_InitializeEx");
    PYSYM(save_thread, "PyEval_SaveThread");
    PYSYM(set_program, "Py_SetProgramName");
    PYSYM(decode, "Py_DecodeLocale");
    PYSYM(get_version, "Py_GetVersion");
#undef PYSYM
    if (is_init == NULL || init_ex == NULL || save_thread == NULL || get_version == NULL) {
        snprintf(err, n, "the loaded library is not a CPython 3 libpython (no Py_InitializeEx)");
        return 0;
    }
#ifndef _WIN32
    /* Several FMUs (separate copies of this shim) may instantiate at once from
     * different threads: check-and-initialize under the process-wide lock, the
     * version too (Py_GetVersion formats into a static buffer that Py_InitializeEx
     * also writes: helgrind reported the two threads' writes). */
    if (!locked) {
        void *sym;
        memcpy(&sym, &is_init, sizeof sym);
        fd = lock_python_of(sym);
    }
#else
    (void)locked;
#endif
    minor = version_minor(get_version());
    if (minor < SHIM_PY_MIN_MINOR) {
        snprintf(err, n, "the Python found is %.20s; this FMU needs CPython 3.%d or newer",
                 get_version(), SHIM_PY_MIN_MINOR);
#ifndef _WIN32
        unlock_file(fd);
#endif
        return 0;
    }
    if (!is_init()) {
        /* UTF-8 mode (PEP 540): FMI strings and resource paths are UTF-8, but an
         * embedded Py_InitializeEx takes the locale's encoding, ASCII in a host
         * that never calls setlocale: a folder named "Ålesund" then failed with
         * UnicodeEncodeError('ascii') in findClass (measured, C host, env -i). */
        int *utf8_mode = NULL;
        p = lib_sym(lib, "Py_UTF8Mode");
        memcpy(&utf8_mode, &p, sizeof p);
        if (utf8_mode != NULL && getenv("PYTHONUTF8") == NULL)
            *utf8_mode = 1;
        if (program != NULL && program[0] != '\0' && set_program != NULL && decode != NULL) {
            void *wide = decode(program, NULL); /* kept for the process's life */
            if (wide != NULL)
                set_program(wide);
        }
        init_ex(0);
        (void)save_thread(); /* release the GIL; pythonfmu takes it per call */
    }
#ifndef _WIN32
    unlock_file(fd);
#endif
    return 1;
}

#ifndef _WIN32
#if defined(__x86_64__)
#define SHIM_MULTIARCH "x86_64-linux-gnu"
#elif defined(__aarch64__)
#define SHIM_MULTIARCH "aarch64-linux-gnu"
#else
#define SHIM_MULTIARCH ""
#endif

/* The libpython of a Python installation prefix, for minor 3.m, or "" */
static int prefix_libpython(const char *prefix, int m, char *out, size_t n)
{
    const char *forms[] = {"%s/lib/libpython3.%d.so.1.0", "%s/lib/" SHIM_MULTIARCH "/libpython3.%d.so.1.0",
                           "%s/lib64/libpython3.%d.so.1.0", "%s/lib/libpython3.%d.so"};
    size_t i;
    for (i = 0; i < sizeof forms / sizeof forms[0]; i++) {
        snprintf(out, n, forms[i], prefix, m);
        if (is_file(out))
            return 1;
    }
    out[0] = '\0';
    return 0;
}

static int has_stdlib(const char *prefix, int m)
{
    char path[2048];
    snprintf(path, sizeof path, "%s/lib/python3.%d/os.py", prefix, m);
    return is_file(path);
}

/* Try one libpython: load it globally (pythonfmu's binary leaves its Py*
 * symbols to the process, fmi-pitfalls item 8), then initialize. */
static int try_libpython(const char *lib, const char *program, const char *prefix, int m,
                         char *tried, size_t ntried)
{
    char err[1024];
    void *h;
    int fd, ok;
    if (prefix != NULL && prefix[0] != '\0' && m > 0 && getenv("PYTHONHOME") == NULL &&
        !has_stdlib(prefix, m)) {
        /* Py_Initialize aborts the process when it finds no standard library */
        append(tried, ntried, "\n  %s: no standard library at %s/lib/python3.%d", lib, prefix, m);
        return 0;
    }
    /* A path is locked BEFORE the dlopen: once libpython is global, another copy of
     * the shim finds Python "in the process" and would otherwise initialize it itself,
     * without this candidate's program name (its venv).  A soname is locked after
     * (ensure_initialized, on the file the loader chose). */
    fd = strchr(lib, '/') != NULL ? lock_file(lib) : -1;
    h = dlopen(lib, RTLD_NOW | RTLD_GLOBAL); /* never closed: the process keeps Python */
    if (h == NULL) {
        lib_error(err, sizeof err);
        append(tried, ntried, "\n  %s: %s", lib, err);
        unlock_file(fd);
        return 0;
    }
    ok = ensure_initialized(h, program, fd >= 0, err, sizeof err);
    unlock_file(fd);
    if (!ok) {
        append(tried, ntried, "\n  %s: %s", lib, err);
        return 0;
    }
    return 1;
}

static int read_line(const char *path, char *out, size_t n)
{
    FILE *f = fopen(path, "r");
    out[0] = '\0';
    if (f == NULL)
        return 0;
    if (fgets(out, (int)n, f) == NULL)
        out[0] = '\0';
    fclose(f);
    out[strcspn(out, "\r\n")] = '\0';
    return out[0] != '\0';
}

/* "key = value" of a pyvenv.cfg */
static int cfg_value(const char *cfg, const char *key, char *out, size_t n)
{
    char line[2048];
    FILE *f = fopen(cfg, "r");
    size_t klen = strlen(key);
    out[0] = '\0';
    if (f == NULL)
        return 0;
    while (fgets(line, sizeof line, f) != NULL) {
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (strncmp(p, key, klen) != 0)
            continue;
        p += klen;
        while (*p == ' ' || *p == '\t') p++;
        if (*p != '=')
            continue;
        p++;
        while (*p == ' ' || *p == '\t') p++;
        p[strcspn(p, "\r\n")] = '\0';
        snprintf(out, n, "%s", p);
        break;
    }
    fclose(f);
    return out[0] != '\0';
}

/* A python3 executable: its installation prefix, the minor version if it can
 * be told from the files, and a libpython of it. */
static int try_executable(const char *exe, char *tried, size_t ntried)
{
    char dir[2048], cfg[2300], home[2048], version[64], real[4096], prefix[2048], lib[2300];
    char *slash;
    int m, minor = -1;

    snprintf(dir, sizeof dir, "%s", exe);
    slash = strrchr(dir, '/');
    if (slash == NULL)
        return 0;
    *slash = '\0';
    /* a virtual environment: its pyvenv.cfg names the base installation; the
     * venv's own executable goes to Python so that its site-packages count */
    snprintf(cfg, sizeof cfg, "%s/../pyvenv.cfg", dir);
    if (cfg_value(cfg, "home", home, sizeof home)) {
        if (cfg_value(cfg, "version", version, sizeof version) ||
            cfg_value(cfg, "version_info", version, sizeof version))
            minor = version_minor(version);
        snprintf(prefix, sizeof prefix, "%s", home);
    } else {
        if (realpath(exe, real) == NULL)
            return 0;
        slash = strrchr(real, '/');
        if (slash != NULL && strncmp(slash + 1, "python3.", 8) == 0)
            minor = atoi(slash + 9);
        if (slash != NULL)
            *slash = '\0';
        snprintf(prefix, sizeof prefix, "%s", real);
    }
    /* prefix = parent of the bin directory */
    slash = strrchr(prefix, '/');
    if (slash == NULL)
        return 0;
    *slash = '\0';
    if (prefix[0] == '\0')
        snprintf(prefix, sizeof prefix, "/");
    for (m = SHIM_PY_MAX_MINOR; m >= SHIM_PY_MIN_MINOR; m--) {
        if (minor > 0 && m != minor)
            continue;
        if (!has_stdlib(prefix, m))
            continue;
        if (!prefix_libpython(prefix, m, lib, sizeof lib)) {
            append(tried, ntried,
                   "\n  %s: Python 3.%d without its shared library libpython3.%d.so.1.0 "
                   "(Debian/Ubuntu: apt install libpython3.%d; a source build: "
                   "./configure --enable-shared)", exe, m, m, m);
            continue;
        }
        if (try_libpython(lib, exe, prefix, m, tried, ntried))
            return 1;
    }
    if (minor > 0 && (minor < SHIM_PY_MIN_MINOR || minor > SHIM_PY_MAX_MINOR))
        append(tried, ntried, "\n  %s: Python 3.%d, this FMU needs 3.%d to 3.%d", exe, minor,
               SHIM_PY_MIN_MINOR, SHIM_PY_MAX_MINOR);
    return 0;
}

/* Find, load and initialize a Python, in this order (docs/fmus.md):
 *  0. the process already has Python (a Python host, or libpython preloaded);
 *  1. NFAD_FMU_LIBPYTHON: a libpython path or soname;
 *  2. binaries/linux64/libpython.txt beside the shim (optional, install time);
 *  3. PYTHONHOME: its lib/libpython3.m.so.1.0;
 *  4. each "python3" on PATH, in PATH order (a venv counts with its packages);
 *  5. /usr/local/bin/python3, /usr/bin/python3;
 *  6. libpython3.m.so.1.0 through the dynamic linker's search path, newest m first.
 * PYTHONHOME and PYTHONPATH, if set, are honoured by Python itself. */
static int find_python(const char *dir, char *err, size_t n)
{
    char tried[6000], name[2048], path[4096], exe[4096];
    const char *env;
    void *self;
    int m;

    self = dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (self != NULL) /* Python is in the process: initialize it if its host did not */
        return ensure_initialized(RTLD_DEFAULT, "", 0, err, n);

    tried[0] = '\0';
    env = getenv(SHIM_LIBPYTHON_ENV);
    if (env != NULL && env[0] != '\0') {
        if (try_libpython(env, "", "", 0, tried, sizeof tried))
            return 1;
    }
    snprintf(path, sizeof path, "%s%s", dir, SHIM_LIBPYTHON_FILE);
    if (read_line(path, name, sizeof name)) {
        /* a relative path with '/' is relative to the shim's directory */
        if (name[0] != '/' && strchr(name, '/') != NULL)
            snprintf(path, sizeof path, "%s%s", dir, name);
        else
            snprintf(path, sizeof path, "%s", name);
        if (try_libpython(path, "", "", 0, tried, sizeof tried))
            return 1;
    }
    env = getenv("PYTHONHOME");
    if (env != NULL && env[0] != '\0') {
        char home[2048];
        snprintf(home, sizeof home, "%s", env);
        home[strcspn(home, ":")] = '\0'; /* "prefix:exec_prefix" */
        for (m = SHIM_PY_MAX_MINOR; m >= SHIM_PY_MIN_MINOR; m--)
            if (prefix_libpython(home, m, path, sizeof path) &&
                try_libpython(path, "", "", 0, tried, sizeof tried))
                return 1;
    }
    env = getenv("PATH");
    if (env != NULL) {
        const char *p = env;
        while (*p) {
            size_t len = strcspn(p, ":");
            if (len > 0 && len < sizeof name) {
                memcpy(name, p, len);
                name[len] = '\0';
                snprintf(exe, sizeof exe, "%s/python3", name);
                if (name[0] == '/' && access(exe, X_OK) == 0 && try_executable(exe, tried, sizeof tried))
                    return 1;
            }
            p += len;
            if (*p == ':')
                p++;
        }
    }
    if (access("/usr/local/bin/python3", X_OK) == 0 &&
        try_executable("/usr/local/bin/python3", tried, sizeof tried))
        return 1;
    if (access("/usr/bin/python3", X_OK) == 0 && try_executable("/usr/bin/python3", tried, sizeof tried))
        return 1;
    for (m = SHIM_PY_MAX_MINOR; m >= SHIM_PY_MIN_MINOR; m--) {
        snprintf(name, sizeof name, "libpython3.%d.so.1.0", m);
        void *h = dlopen(name, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
        if (h == NULL)
            h = dlopen(name, RTLD_NOW | RTLD_GLOBAL);
        if (h == NULL)
            continue;
        {
            /* derive the prefix from where the library is, and present that
             * prefix's executable to Python (if it has one) */
            Dl_info info;
            void *sym = dlsym(h, "Py_IsInitialized");
            char prefix[2048] = "";
            char program[2300] = "";
            if (sym != NULL && dladdr(sym, &info) != 0 && info.dli_fname != NULL) {
                char *cut;
                snprintf(prefix, sizeof prefix, "%s", info.dli_fname);
                cut = strstr(prefix, "/lib/");
                if (cut == NULL)
                    cut = strstr(prefix, "/lib64/");
                if (cut != NULL)
                    *cut = '\0';
                snprintf(program, sizeof program, "%s/bin/python3.%d", prefix, m);
                if (access(program, X_OK) != 0)
                    program[0] = '\0';
            }
            if (prefix[0] != '\0' && getenv("PYTHONHOME") == NULL && !has_stdlib(prefix, m)) {
                append(tried, sizeof tried, "\n  %s: no standard library at %s/lib/python3.%d",
                       name, prefix, m);
                continue;
            }
            if (ensure_initialized(h, program, 0, err, n))
                return 1;
            append(tried, sizeof tried, "\n  %s: %s", name, err);
        }
    }
    snprintf(err, n,
             "no usable Python found for this FMU: it needs CPython 3.%d-3.%d with its shared "
             "library (Debian/Ubuntu: apt install python3 libpython3.11 python3-numpy "
             "python3-scipy), or NFAD_FMU_LIBPYTHON=/path/to/libpython3.X.so.1.0; %s. "
             "Tried, in order:%s",
             SHIM_PY_MIN_MINOR, SHIM_PY_MAX_MINOR, SHIM_NEEDS,
             tried[0] ? tried : "\n  (no candidate: no python3 on PATH, no libpython3.X.so.1.0)");
    return 0;
}
#else  /* _WIN32 */
/* pythonfmu's DLL imports python3.dll: Windows' loader finds it (PATH, the
 * host's directory).  Once it is loaded, initialize as on Linux. */
static int find_python(const char *dir, char *err, size_t n)
{
    HMODULE py = GetModuleHandleA("python3.dll");
    (void)dir;
    if (py == NULL)
        return 1; /* a stand-in inner without Python (tests), or it failed to load */
    return ensure_initialized((void *)py, "", 0, err, n);
}
#endif

/* ------------------------------------------------------------------------- */
/* Loading the inner library                                                 */
/* ------------------------------------------------------------------------- */
#define RESOLVE(field)                                                        \
    do {                                                                      \
        void *sym_ = lib_sym(g_inner_handle, "fmi2" #field);                  \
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
    size_t len;
    FILE *f;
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

static void pin_self(void)
{
#ifdef _WIN32
    /* as -z nodelete on Linux: the shim's globals must outlive FreeLibrary */
    HMODULE self;
    GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS | GET_MODULE_HANDLE_EX_FLAG_PIN,
                       (LPCSTR)(void *)&shim_anchor, &self);
#endif
}

/* At exit, with pythonfmu's library still loaded (an instance not freed, or
 * dead after fmi2Fatal), its static std::shared_ptr<PyState> is destroyed by
 * an exit handler and then its ELF destructor (onLibraryUnload ->
 * finalizePythonInterpreter) resets that destroyed shared_ptr again: a double
 * free ("free(): corrupted unsorted chunks", SIGABRT in 3 of 3 runs; valgrind:
 * invalid read in finalizePythonInterpreter, block freed by
 * __run_exit_handlers).  This handler, registered after each load of the
 * inner (exit handlers run last-registered first), empties the shared_ptr
 * before its destructor runs; the later reset is then a no-op.  The PyState
 * never owns the interpreter (ensure_initialized), so nothing is finalized. */
static int g_exit_done = 0;
static void at_exit_release_pystate(void)
{
    void (*finalize)(void) = NULL;
    void *symbol;
    lock_global();
    if (!g_exit_done && g_inner_handle != NULL) {
        symbol = lib_sym(g_inner_handle, "finalizePythonInterpreter");
        memcpy(&finalize, &symbol, sizeof symbol);
        if (finalize != NULL)
            finalize();
    }
    g_exit_done = 1;
    unlock_global();
}

static void load_inner(void)
{
    char dir[1024];
    char path[1200];
    char err[1024];

    pin_self();
    own_dir(dir, sizeof dir);
#ifndef _WIN32
    if (!find_python(dir, g_load_error, sizeof g_load_error))
        return;
#endif
    snprintf(path, sizeof path, "%s%s", dir, SHIM_INNER_NAME);
    g_inner_handle = lib_open(path);
    if (g_inner_handle == NULL) {
        lib_error(err, sizeof err);
        snprintf(g_load_error, sizeof g_load_error,
                 "cannot load %s: %s"
#ifdef _WIN32
                 " (it needs python3.dll of a CPython 3.%d+ on PATH)"
#endif
                 "; %s",
                 path, err,
#ifdef _WIN32
                 SHIM_PY_MIN_MINOR,
#endif
                 SHIM_NEEDS);
        return;
    }
#ifdef _WIN32
    if (!find_python(dir, g_load_error, sizeof g_load_error)) {
        lib_close(g_inner_handle);
        g_inner_handle = NULL;
        return;
    }
#endif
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
    atexit(at_exit_release_pystate); /* Windows: untested there (no CPython) */
    g_inner_ok = 1;
}

/* Load the inner if needed and count one more user of it (caller: release). */
static int acquire_inner(void)
{
    int ok;
    lock_global();
    if (g_inner_handle == NULL) {
        g_inner_ok = 0;
        g_load_error[0] = '\0';
        load_inner();
    }
    ok = g_inner_ok;
    if (ok)
        g_live_instances++;
    unlock_global();
    return ok;
}

/* One user fewer; unload the inner when nobody uses it any more. */
static void release_inner(void)
{
    lock_global();
    if (g_live_instances > 0)
        g_live_instances--;
    if (g_live_instances == 0 && !g_keep_loaded && g_inner_handle != NULL) {
        /* Release pythonfmu's PyState (a std::thread plus its state) now, while
         * the host is alive: the library usually stays mapped after dlclose (its
         * C++ unique symbols make it NODELETE), and its static destructors then
         * ran at process exit, after a Python host had finalized its
         * interpreter: "corrupted double-linked list" in 4 of 10 runs, 0 of 22
         * with this call.  The PyState never owns the interpreter (the shim
         * initialized it first: ensure_initialized), so this never finalizes
         * Python; it only joins PyState's finished thread. */
        void (*finalize)(void) = NULL;
        void *symbol = lib_sym(g_inner_handle, "finalizePythonInterpreter");
        memcpy(&finalize, &symbol, sizeof symbol);
        if (finalize != NULL)
            finalize();
        lib_close(g_inner_handle);
        g_inner_handle = NULL;
        g_inner_ok = 0;
        memset(&g_inner, 0, sizeof g_inner);
    }
    unlock_global();
}

/* ------------------------------------------------------------------------- */
/* Resource locations (FMI 2.0 section 2.1.5; RFC 8089)                      */
/* ------------------------------------------------------------------------- */
static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* file URI -> local path, or 0 with a reason.  Accepted: file:/abs,
 * file:///abs, file://localhost/abs (any case), percent-encoding of any byte
 * (UTF-8 names), a trailing slash; on Windows file:///C:/dir and
 * file://server/share (UNC).  A plain absolute path is taken as it is (some
 * hosts pass one).  pythonfmu 0.7.0 itself strips only "file://" and decodes
 * only %20: the other forms reached PyObject_Call(NULL) and segfaulted
 * (fmi-pitfalls item 23). */
static int resource_path(const char *uri, char *out, size_t n, char *why, size_t nwhy)
{
    const char *p;
    size_t j = 0;
    if (uri == NULL) {
        snprintf(why, nwhy, "the resource location is NULL; this FMU needs its resources folder");
        return 0;
    }
    if (strncasecmp(uri, "file:", 5) == 0) {
        p = uri + 5;
        if (p[0] == '/' && p[1] == '/') {
            const char *auth = p + 2;
            size_t alen = strcspn(auth, "/");
            if (alen == 0 || (alen == 9 && strncasecmp(auth, "localhost", 9) == 0)) {
                p = auth + alen;
            } else {
#ifdef _WIN32
                p = uri + 5; /* file://server/share -> //server/share (UNC) */
#else
                snprintf(why, nwhy, "the resource location \"%.400s\" names the host \"%.*s\"; "
                         "only local files (file:///path or file://localhost/path) can be used",
                         uri, (int)(alen > 200 ? 200 : alen), auth);
                return 0;
#endif
            }
        }
        if (p[0] != '/') {
            snprintf(why, nwhy, "the resource location \"%.400s\" is not an absolute file URI "
                     "(file:///absolute/path)", uri);
            return 0;
        }
#ifdef _WIN32
        /* /C:/dir or /C|/dir -> C:/dir */
        if (isalpha((unsigned char)p[1]) && (p[2] == ':' || p[2] == '|') &&
            (p[3] == '/' || p[3] == '\0')) {
            out[j++] = p[1];
            out[j++] = ':';
            p += 3;
        }
#endif
    } else if (uri[0] == '/'
#ifdef _WIN32
               || (isalpha((unsigned char)uri[0]) && uri[1] == ':')
#endif
    ) {
        p = uri; /* a plain path */
    } else {
        snprintf(why, nwhy, "the resource location \"%.400s\" is not a file URI "
                 "(file:///absolute/path, FMI 2.0 section 2.1.5)", uri);
        return 0;
    }
    for (; *p && *p != '?' && *p != '#'; p++) {
        int c = (unsigned char)*p;
        if (c == '%') {
            int hi = hexval((unsigned char)p[1]), lo = hi >= 0 ? hexval((unsigned char)p[2]) : -1;
            if (hi < 0 || lo < 0) {
                snprintf(why, nwhy, "the resource location \"%.400s\" has a bad percent-encoding "
                         "(%% must be followed by two hex digits)", uri);
                return 0;
            }
            c = hi * 16 + lo;
            if (c == 0) {
                snprintf(why, nwhy, "the resource location \"%.400s\" encodes a NUL byte", uri);
                return 0;
            }
            p += 2;
        }
        if (j + 2 >= n) {
            snprintf(why, nwhy, "the resource location is too long (%zu characters)", strlen(uri));
            return 0;
        }
        out[j++] = (char)c;
    }
    while (j > 1 && out[j - 1] == '/')
        j--; /* pythonfmu appends "/<module>.py" */
    out[j] = '\0';
    /* pythonfmu rewrites "%20" to " " and drops "file://" in whatever it gets */
    if (strstr(out, "%20") != NULL || strstr(out, "file://") != NULL) {
        snprintf(why, nwhy, "the resources folder \"%.400s\" contains \"%%20\" or \"file://\" in "
                 "its name, which pythonfmu 0.7.0 would rewrite; extract the FMU elsewhere", out);
        return 0;
    }
    if (!is_dir(out)) {
        snprintf(why, nwhy, "the resource location \"%.400s\" is the folder \"%.400s\", which does "
                 "not exist (the host should pass the FMU's extracted resources folder)", uri, out);
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------------- */
/* Argument checks                                                           */
/* ------------------------------------------------------------------------- */
/* strict UTF-8 (RFC 3629: no overlongs, no surrogates, <= U+10FFFF) */
static int valid_utf8(const unsigned char *s)
{
    while (*s) {
        unsigned c = *s;
        int k, i;
        unsigned cp;
        if (c < 0x80) { s++; continue; }
        if (c >= 0xC2 && c <= 0xDF) { k = 1; cp = c & 0x1F; }
        else if (c >= 0xE0 && c <= 0xEF) { k = 2; cp = c & 0x0F; }
        else if (c >= 0xF0 && c <= 0xF4) { k = 3; cp = c & 0x07; }
        else return 0;
        for (i = 1; i <= k; i++) {
            if ((s[i] & 0xC0) != 0x80)
                return 0;
            cp = (cp << 6) | (s[i] & 0x3F);
        }
        if ((k == 2 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) ||
            (k == 3 && (cp < 0x10000 || cp > 0x10FFFF)))
            return 0;
        s += k + 1;
    }
    return 1;
}

/* arrays may be NULL only when empty */
#define CHECK_ARRAYS(s, fn, vr, nvr, values)                                          \
    do {                                                                              \
        if ((nvr) > 0 && ((vr) == NULL || (values) == NULL)) {                        \
            shim_log((s), fmi2Error, fn ": %zu value references but a NULL array", \
                     (size_t)(nvr));                                                  \
            return fmi2Error;                                                         \
        }                                                                             \
    } while (0)

/* ------------------------------------------------------------------------- */
/* FMU states: the ones handed out, per instance                             */
/* ------------------------------------------------------------------------- */
static int state_index(const ShimInstance *s, fmi2FMUstate st)
{
    size_t i;
    for (i = 0; i < s->n_states; i++)
        if (s->states[i] == st)
            return (int)i;
    return -1;
}

static int state_add(ShimInstance *s, fmi2FMUstate st)
{
    if (s->n_states == s->cap_states) {
        size_t cap = s->cap_states ? 2 * s->cap_states : 8;
        fmi2FMUstate *grown = (fmi2FMUstate *)realloc(s->states, cap * sizeof *grown);
        if (grown == NULL)
            return 0;
        s->states = grown;
        s->cap_states = cap;
    }
    s->states[s->n_states++] = st;
    return 1;
}

static void state_remove(ShimInstance *s, int i)
{
    s->states[i] = s->states[--s->n_states];
}

/* Serialized states: a header the shim checks before any byte reaches Python
 * (pythonfmu parses with json.loads and turns the exception into fmi2Fatal,
 * freeing the slave: issue 10).  Header, little-endian: "NFADFMU1", a hash of
 * the GUID, the payload length, a CRC-32 of the payload, 4 zero bytes. */
#define STATE_MAGIC "NFADFMU1"
#define STATE_HEADER 32

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 1469598103934665603ULL;
    for (; s != NULL && *s; s++) {
        h ^= (unsigned char)*s;
        h *= 1099511628211ULL;
    }
    return h;
}

static uint32_t crc32_of(const unsigned char *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static void put64(unsigned char *p, uint64_t v)
{
    int i;
    for (i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

static uint64_t get64(const unsigned char *p)
{
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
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

#ifdef SHIM_FAST
typedef struct {
    int (*GILState_Ensure)(void);
    void (*GILState_Release)(int);
    PyObj *(*Sys_GetObject)(const char *);
    PyObj *(*Dict_GetItemString)(PyObj *, const char *);
    PyObj *(*Dict_GetItem)(PyObj *, PyObj *);
    int (*Dict_DelItem)(PyObj *, PyObj *);
    PyObj *(*Object_GetAttrString)(PyObj *, const char *);
    PyObj *(*Object_CallObject)(PyObj *, PyObj *);
    PyObj *(*Object_Str)(PyObj *);
    PyObj *(*Unicode_FromString)(const char *);
    int (*Object_IsTrue)(PyObj *);
    PyObj *(*Tuple_New)(shim_ssize_t);
    int (*Tuple_SetItem)(PyObj *, shim_ssize_t, PyObj *);
    PyObj *(*Tuple_GetItem)(PyObj *, shim_ssize_t);
    PyObj *(*Float_FromDouble)(double);
    double (*Float_AsDouble)(PyObj *);
    PyObj *(*Long_FromLong)(long);
    PyObj *(*Long_FromUnsignedLong)(unsigned long);
    long (*Long_AsLong)(PyObj *);
    PyObj *(*Err_Occurred)(void);
    void (*Err_Clear)(void);
    void (*Err_Fetch)(PyObj **, PyObj **, PyObj **);
    const char *(*Unicode_AsUTF8AndSize)(PyObj *, shim_ssize_t *);
    shim_ssize_t (*List_Size)(PyObj *);
    PyObj *(*List_GetItem)(PyObj *, shim_ssize_t);
    int (*List_SetSlice)(PyObj *, shim_ssize_t, shim_ssize_t, PyObj *);
    void (*IncRef)(PyObj *);
    void (*DecRef)(PyObj *);
    unsigned long (*Thread_get_thread_ident)(void);
    PyObj *(*Object_GetAttr)(PyObj *, PyObj *);
    int (*Object_SetAttr)(PyObj *, PyObj *, PyObj *);
    PyObj *(*Object_CallMethodObjArgs)(PyObj *, PyObj *, ...);
    PyObj *(*Unicode_InternFromString)(const char *);
    shim_ssize_t (*Tuple_Size)(PyObj *);
    void (*Err_NormalizeException)(PyObj **, PyObj **, PyObj **);
    int (*Exception_SetTraceback)(PyObj *, PyObj *);
    int (*Err_ExceptionMatches)(PyObj *);
    PyObj **Exc_AttributeError;
    PyObj *None, *True_, *False_;
} PyApi;

/* attribute and method names, interned once (GIL held) */
typedef struct {
    PyObj *phase, *checked_step, *time, *stop_limit, *fault_time, *advance, *refresh_outputs,
        *inputs_changed, *refresh_failed, *step_failed, *outputs, *inputs;
} PyNames;
static PyNames N;

static PyApi P;
static int g_py_api = 0; /* 0 not tried, 1 resolved, -1 unavailable */

#define FAST_PROTOCOL 2 /* 2: Port.slave, .model, .step_complete, .inputs, .outputs, .refresh_failed, .step_failed */
#define FAST_REGISTRY "_nfad_fmi_fastpath"

/* resolve the C API once (global lock held by the caller) */
static int fast_api(void)
{
    void *p;
    if (g_py_api != 0)
        return g_py_api > 0;
    g_py_api = -1;
#define PYFN(field, name)                                \
    do {                                                 \
        p = dlsym(RTLD_DEFAULT, name);                   \
        if (p == NULL)                                   \
            return 0;                                    \
        memcpy(&P.field, &p, sizeof p);                  \
    } while (0)
    PYFN(GILState_Ensure, "PyGILState_Ensure");
    PYFN(GILState_Release, "PyGILState_Release");
    PYFN(Sys_GetObject, "PySys_GetObject");
    PYFN(Dict_GetItemString, "PyDict_GetItemString");
    PYFN(Dict_GetItem, "PyDict_GetItem");
    PYFN(Dict_DelItem, "PyDict_DelItem");
    PYFN(Object_GetAttrString, "PyObject_GetAttrString");
    PYFN(Object_CallObject, "PyObject_CallObject");
    PYFN(Object_Str, "PyObject_Str");
    PYFN(Unicode_FromString, "PyUnicode_FromString");
    PYFN(Object_IsTrue, "PyObject_IsTrue");
    PYFN(Tuple_New, "PyTuple_New");
    PYFN(Tuple_SetItem, "PyTuple_SetItem");
    PYFN(Tuple_GetItem, "PyTuple_GetItem");
    PYFN(Float_FromDouble, "PyFloat_FromDouble");
    PYFN(Float_AsDouble, "PyFloat_AsDouble");
    PYFN(Long_FromLong, "PyLong_FromLong");
    PYFN(Long_FromUnsignedLong, "PyLong_FromUnsignedLong");
    PYFN(Long_AsLong, "PyLong_AsLong");
    PYFN(Err_Occurred, "PyErr_Occurred");
    PYFN(Err_Clear, "PyErr_Clear");
    PYFN(Err_Fetch, "PyErr_Fetch");
    PYFN(Unicode_AsUTF8AndSize, "PyUnicode_AsUTF8AndSize");
    PYFN(List_Size, "PyList_Size");
    PYFN(List_GetItem, "PyList_GetItem");
    PYFN(List_SetSlice, "PyList_SetSlice");
    PYFN(IncRef, "Py_IncRef");
    PYFN(DecRef, "Py_DecRef");
    PYFN(Thread_get_thread_ident, "PyThread_get_thread_ident");
    PYFN(Object_GetAttr, "PyObject_GetAttr");
    PYFN(Object_SetAttr, "PyObject_SetAttr");
    PYFN(Object_CallMethodObjArgs, "PyObject_CallMethodObjArgs");
    PYFN(Unicode_InternFromString, "PyUnicode_InternFromString");
    PYFN(Tuple_Size, "PyTuple_Size");
    PYFN(Err_NormalizeException, "PyErr_NormalizeException");
    PYFN(Exception_SetTraceback, "PyException_SetTraceback");
    PYFN(Err_ExceptionMatches, "PyErr_ExceptionMatches");
    PYFN(Exc_AttributeError, "PyExc_AttributeError");
    PYFN(None, "_Py_NoneStruct");
    PYFN(True_, "_Py_TrueStruct");
    PYFN(False_, "_Py_FalseStruct");
#undef PYFN
    g_py_api = 1;
    return 1;
}

static void fast_decref(PyObj *o)
{
    if (o != NULL)
        P.DecRef(o);
}

static const char *fast_utf8(PyObj *o)
{
    shim_ssize_t n;
    const char *t = o != NULL ? P.Unicode_AsUTF8AndSize(o, &n) : NULL;
    if (t == NULL)
        P.Err_Clear();
    return t;
}

/* this thread's entry of the registry (fast.py): a new reference or NULL */
static PyObj *fast_pending(int take)
{
    PyObj *modules = P.Sys_GetObject("modules"); /* borrowed */
    PyObj *registry, *pending, *key, *ref = NULL;
    if (modules == NULL)
        return NULL;
    registry = P.Dict_GetItemString(modules, FAST_REGISTRY); /* borrowed */
    if (registry == NULL)
        return NULL;
    pending = P.Object_GetAttrString(registry, "pending");
    key = P.Long_FromUnsignedLong(P.Thread_get_thread_ident());
    if (pending != NULL && key != NULL) {
        ref = P.Dict_GetItem(pending, key); /* borrowed, no exception when absent */
        if (ref != NULL) {
            P.IncRef(ref);
            if (P.Dict_DelItem(pending, key) != 0)
                P.Err_Clear();
        }
    }
    fast_decref(key);
    fast_decref(pending);
    P.Err_Clear();
    if (ref != NULL && take) {
        PyObj *port = P.Object_CallObject(ref, NULL); /* the weakref's target or None */
        P.DecRef(ref);
        if (port == NULL)
            P.Err_Clear();
        return port;
    }
    fast_decref(ref);
    return NULL;
}

/* before the inner fmi2Instantiate / fmi2Reset: no stale entry of this thread */
static void fast_forget(void)
{
    int g;
    lock_global();
    if (!fast_api()) {
        unlock_global();
        return;
    }
    unlock_global();
    g = P.GILState_Ensure();
    (void)fast_pending(0);
    P.GILState_Release(g);
}

/* the interned names (GIL held); 0 if Python could not make them */
static int fast_names(void)
{
    if (N.inputs != NULL)
        return 1;
#define NAME(field, text)                                   \
    do {                                                    \
        if (N.field == NULL)                                \
            N.field = P.Unicode_InternFromString(text);     \
        if (N.field == NULL) {                              \
            P.Err_Clear();                                  \
            return 0;                                       \
        }                                                   \
    } while (0)
    NAME(phase, "_phase");
    NAME(checked_step, "_checked_step");
    NAME(time, "_time");
    NAME(stop_limit, "_stop_limit");
    NAME(fault_time, "fault_time");
    NAME(advance, "advance");
    NAME(refresh_outputs, "refresh_outputs");
    NAME(inputs_changed, "_inputs_changed");
    NAME(refresh_failed, "refresh_failed");
    NAME(step_failed, "step_failed");
    NAME(outputs, "outputs");
    NAME(inputs, "inputs"); /* last: set means all are */
#undef NAME
    return 1;
}

/* after the inner fmi2Instantiate / fmi2Reset: the Port its slave announced */
static void fast_take(ShimInstance *s)
{
    PyObj *port, *protocol, *name;
    const char *text;
    int g, ok = 0;
    lock_global();
    ok = fast_api();
    unlock_global();
    /* NFAD_FMU_NO_FAST_PATH=1: pythonfmu's path for every call (benchmarks, diagnosis) */
    if (!ok || (getenv("NFAD_FMU_NO_FAST_PATH") != NULL && getenv("NFAD_FMU_NO_FAST_PATH")[0] != '\0'))
        return;
    g = P.GILState_Ensure();
    port = fast_pending(1);
    ok = 0;
    if (port != NULL && port != P.None) {
        protocol = P.Object_GetAttrString(port, "protocol");
        name = P.Object_GetAttrString(port, "instance_name");
        text = fast_utf8(name);
        if (protocol != NULL && P.Long_AsLong(protocol) == FAST_PROTOCOL && text != NULL &&
            s->name != NULL && strcmp(text, s->name) == 0) {
            s->fast.queue = P.Object_GetAttrString(port, "log_queue");
            s->fast.step = P.Object_GetAttrString(port, "step");
            s->fast.slave = P.Object_GetAttrString(port, "slave");
            s->fast.model = P.Object_GetAttrString(port, "model");
            s->fast.step_complete = P.Object_GetAttrString(port, "step_complete");
            ok = s->fast.queue != NULL && s->fast.step != NULL && s->fast.slave != NULL &&
                 s->fast.model != NULL && s->fast.step_complete != NULL && fast_names();
        }
        fast_decref(protocol);
        fast_decref(name);
        P.Err_Clear();
    }
    if (ok) {
        s->fast.port = port;
        s->fast.on = 1;
    } else {
        fast_decref(s->fast.queue);
        fast_decref(s->fast.step);
        fast_decref(s->fast.slave);
        fast_decref(s->fast.model);
        fast_decref(s->fast.step_complete);
        s->fast.queue = s->fast.step = s->fast.slave = s->fast.model = s->fast.step_complete = NULL;
        fast_decref(port);
    }
    P.GILState_Release(g);
}

/* a slot's references and arrays (GIL held) */
static void fast_slot_clear(FastSlot *slot)
{
    size_t i;
    if (slot->names != NULL)
        for (i = 0; i < slot->nvr; i++)
            fast_decref(slot->names[i]);
    fast_decref(slot->fn);
    free(slot->names);
    free(slot->lo);
    free(slot->hi);
    free(slot->vr);
    memset(slot, 0, sizeof *slot);
}

/* drop every Python reference of the fast path (before free and reset) */
static void fast_release(ShimInstance *s)
{
    int g, k, i;
    if (s->fast.port == NULL && !s->fast.on)
        return;
    g = P.GILState_Ensure();
    for (k = 0; k < FAST_KINDS; k++)
        for (i = 0; i < FAST_SLOTS; i++)
            fast_slot_clear(&s->fast.slots[k][i]);
    fast_decref(s->fast.slave);
    fast_decref(s->fast.model);
    fast_decref(s->fast.step_complete);
    fast_decref(s->fast.step);
    fast_decref(s->fast.queue);
    fast_decref(s->fast.port);
    P.GILState_Release(g);
    memset(&s->fast, 0, sizeof s->fast);
}

/* messages the slave queued during the call, as pythonfmu passes them on */
static void fast_drain(ShimInstance *s)
{
    shim_ssize_t n = P.List_Size(s->fast.queue), i;
    if (n <= 0) {
        if (n < 0)
            P.Err_Clear();
        return;
    }
    for (i = 0; i < n; i++) {
        PyObj *msg = P.List_GetItem(s->fast.queue, i); /* borrowed */
        PyObj *status = msg ? P.Object_GetAttrString(msg, "status") : NULL;
        PyObj *category = msg ? P.Object_GetAttrString(msg, "category") : NULL;
        PyObj *text = msg ? P.Object_GetAttrString(msg, "msg") : NULL;
        long st = status ? P.Long_AsLong(status) : (long)fmi2Error;
        const char *cat = fast_utf8(category), *message = fast_utf8(text);
        if (st < 0 || st > (long)fmi2Pending)
            st = fmi2Error;
        P.Err_Clear();
        shim_logger(s, s->name, (fmi2Status)st, cat ? cat : "", message ? message : "");
        fast_decref(status);
        fast_decref(category);
        fast_decref(text);
    }
    if (P.List_SetSlice(s->fast.queue, 0, n, NULL) != 0)
        P.Err_Clear();
}

/* an exception from a writer or do_step: what pythonfmu's path makes of it,
 * fmi2Fatal (the glue lets none out but fault_kind = "fatal" raises on purpose);
 * end_call then marks the instance dead and no further call enters Python */
static fmi2Status fast_raised(ShimInstance *s, const char *fn)
{
    PyObj *type = NULL, *value = NULL, *tb = NULL, *text;
    const char *message;
    P.Err_Fetch(&type, &value, &tb);
    text = value != NULL ? P.Object_Str(value) : NULL;
    message = fast_utf8(text);
    P.Err_Clear();
    shim_log(s, fmi2Fatal, "%s: the Python slave raised: %s", fn, message ? message : "an exception");
    fast_decref(text);
    fast_decref(type);
    fast_decref(value);
    fast_decref(tb);
    s->fast.on = 0; /* the references stay until free */
    return fmi2Fatal;
}

static const char *const FAST_KIND_NAME[FAST_KINDS] = {"real", "integer", "real", "integer"};

/* the exception being raised, normalized, with its traceback attached (as an
 * except clause would see it): a new reference or NULL; the error is cleared */
static PyObj *fast_exception(void)
{
    PyObj *type = NULL, *value = NULL, *tb = NULL;
    P.Err_Fetch(&type, &value, &tb);
    if (type != NULL)
        P.Err_NormalizeException(&type, &value, &tb);
    if (value != NULL && tb != NULL && P.Exception_SetTraceback(value, tb) != 0)
        P.Err_Clear();
    fast_decref(type);
    fast_decref(tb);
    return value;
}

/* the float value of obj.name: 1 and *x, or 0 (no such attribute, not a number) */
static int fast_float(PyObj *obj, PyObj *name, double *x)
{
    PyObj *o = P.Object_GetAttr(obj, name);
    if (o == NULL) {
        P.Err_Clear();
        return 0;
    }
    *x = P.Float_AsDouble(o);
    P.DecRef(o);
    if (*x == -1.0 && P.Err_Occurred() != NULL) {
        P.Err_Clear();
        return 0;
    }
    return 1;
}

/* Port.outputs' plan (fallback, names) or Port.inputs' (fallback, names, lows,
 * highs) into an empty slot: 1, or 0 and the slot left empty (then the slot gets
 * Port.reader's or Port.writer's callable) */
static int fast_plan(FastSlot *slot, PyObj *plan, size_t nvr, int ranged)
{
    PyObj *fn, *names, *lows = NULL, *highs = NULL;
    shim_ssize_t n = (shim_ssize_t)nvr;
    size_t i;
    if (plan == P.None || P.Tuple_Size(plan) != (ranged ? 4 : 2)) {
        P.Err_Clear();
        return 0;
    }
    fn = P.Tuple_GetItem(plan, 0); /* borrowed, all of them */
    names = P.Tuple_GetItem(plan, 1);
    if (ranged) {
        lows = P.Tuple_GetItem(plan, 2);
        highs = P.Tuple_GetItem(plan, 3);
    }
    if (P.Tuple_Size(names) != n ||
        (ranged && (P.Tuple_Size(lows) != n || P.Tuple_Size(highs) != n))) {
        P.Err_Clear();
        return 0;
    }
    slot->names = (PyObj **)calloc(nvr, sizeof *slot->names);
    slot->lo = ranged ? (double *)malloc(nvr * sizeof *slot->lo) : NULL;
    slot->hi = ranged ? (double *)malloc(nvr * sizeof *slot->hi) : NULL;
    for (i = 0; slot->names != NULL && (!ranged || (slot->lo != NULL && slot->hi != NULL)) && i <= nvr;
         i++) {
        if (i == nvr) { /* every bound read: take the references */
            for (i = 0; i < nvr; i++) {
                slot->names[i] = P.Tuple_GetItem(names, (shim_ssize_t)i);
                P.IncRef(slot->names[i]);
            }
            P.IncRef(fn);
            slot->fn = fn;
            slot->nvr = nvr;
            return 1;
        }
        if (!ranged)
            continue;
        slot->lo[i] = P.Float_AsDouble(P.Tuple_GetItem(lows, (shim_ssize_t)i));
        slot->hi[i] = P.Float_AsDouble(P.Tuple_GetItem(highs, (shim_ssize_t)i));
        if (P.Err_Occurred() != NULL)
            break;
    }
    P.Err_Clear();
    free(slot->names);
    free(slot->lo);
    free(slot->hi);
    slot->names = NULL;
    slot->lo = slot->hi = NULL;
    return 0;
}

/* the prepared slot for (kind, vr[]), or NULL (no memory): its fn is Py_None
 * (also when nothing could be prepared) for pythonfmu's path */
static FastSlot *fast_lookup(ShimInstance *s, int kind, const fmi2ValueReference vr[], size_t nvr)
{
    FastSlot *slot = s->fast.slots[kind], *chosen;
    PyObj *refs, *method, *args, *plan, *fn = NULL;
    size_t i;
    int k;
    for (k = 0; k < FAST_SLOTS; k++)
        if (slot[k].fn != NULL && slot[k].nvr == nvr &&
            memcmp(slot[k].vr, vr, nvr * sizeof *vr) == 0)
            return &slot[k];
    /* round robin over the slots; a host rarely uses more than a few sets */
    k = s->fast.next[kind];
    s->fast.next[kind] = (k + 1) % FAST_SLOTS;
    chosen = &slot[k];
    fast_slot_clear(chosen);
    refs = P.Tuple_New((shim_ssize_t)nvr);
    for (i = 0; refs != NULL && i < nvr; i++)
        P.Tuple_SetItem(refs, (shim_ssize_t)i, P.Long_FromUnsignedLong(vr[i]));
    args = P.Tuple_New(2);
    if (refs != NULL && args != NULL) {
        P.Tuple_SetItem(args, 0, P.Unicode_FromString(FAST_KIND_NAME[kind]));
        P.Tuple_SetItem(args, 1, refs); /* steals */
        refs = NULL;
        { /* values read, or inputs checked and set, in C where they can be */
            int ranged = kind >= FAST_SET_REAL;
            method = P.Object_GetAttr(s->fast.port, ranged ? N.inputs : N.outputs);
            plan = method != NULL ? P.Object_CallObject(method, args) : NULL;
            if (plan == NULL || !fast_plan(chosen, plan, nvr, ranged))
                P.Err_Clear();
            fast_decref(plan);
            fast_decref(method);
        }
        if (chosen->fn == NULL) {
            method = P.Object_GetAttrString(s->fast.port, kind < FAST_SET_REAL ? "reader" : "writer");
            fn = method != NULL ? P.Object_CallObject(method, args) : NULL;
            fast_decref(method);
        }
    }
    fast_decref(refs);
    fast_decref(args);
    if (chosen->fn == NULL) {
        if (fn == NULL) {
            P.Err_Clear();
            P.IncRef(P.None);
            fn = P.None;
        }
        chosen->fn = fn;
        chosen->nvr = nvr;
    }
    chosen->vr = (fmi2ValueReference *)malloc(nvr * sizeof *vr);
    if (chosen->vr == NULL) {
        fast_slot_clear(chosen);
        return NULL;
    }
    memcpy(chosen->vr, vr, nvr * sizeof *vr);
    return chosen;
}

/* 1 if the slave's phase is stepComplete (the states module's object itself), else 0
 * with no Python error left set */
static int fast_step_complete(ShimInstance *s)
{
    PyObj *phase = P.Object_GetAttr(s->fast.slave, N.phase);
    int ok = phase != NULL && phase == s->fast.step_complete;
    fast_decref(phase);
    if (!ok)
        P.Err_Clear();
    return ok;
}

/* value[i] = item as fmi2Real (kind FAST_GET_REAL) or fmi2Integer (in range): 1 if it
 * is one (item NULL or not a number: 0, a Python error may be set) */
static int fast_store(int kind, PyObj *item, void *value, size_t i)
{
    if (item == NULL)
        return 0;
    if (kind == FAST_GET_REAL) {
        double x = P.Float_AsDouble(item);
        if (x == -1.0 && P.Err_Occurred() != NULL)
            return 0;
        ((fmi2Real *)value)[i] = x;
        return 1;
    }
    long x = P.Long_AsLong(item);
    if ((x == -1 && P.Err_Occurred() != NULL) || x < INT32_MIN || x > INT32_MAX)
        return 0;
    ((fmi2Integer *)value)[i] = (fmi2Integer)x;
    return 1;
}

/* Values read in C (Port.outputs) while the slave's phase is the stepComplete
 * constant, where the glue's reader (fast.py, Port.reader) reads them as they are:
 * 1, or 0 (the host's array maybe partly written, which the next answer overwrites) for the slot's
 * reader, which decides in any other phase; also when an attribute cannot be read
 * or is not a number (then the reader's value fails too and pythonfmu's path answers). */
static int fast_get_values(ShimInstance *s, int kind, const FastSlot *slot, void *value)
{
    PyObj *item;
    size_t i;
    int ok = fast_step_complete(s);
    for (i = 0; ok && i < slot->nvr; i++) {
        item = P.Object_GetAttr(s->fast.model, slot->names[i]);
        ok = fast_store(kind, item, value, i);
        fast_decref(item);
    }
    if (!ok)
        P.Err_Clear();
    return ok;
}

/* fmi2GetReal / fmi2GetInteger: 1 if answered (*status set), 0 for pythonfmu's path */
static int fast_get(ShimInstance *s, int kind, const fmi2ValueReference vr[], size_t nvr,
                    void *value, fmi2Status *status)
{
    FastSlot *slot;
    PyObj *r;
    size_t i;
    int g, ok = 1;
    if (!s->fast.on || nvr == 0)
        return 0;
    g = P.GILState_Ensure();
    slot = fast_lookup(s, kind, vr, nvr);
    if (slot != NULL && slot->names != NULL && fast_get_values(s, kind, slot, value)) {
        fast_drain(s);
        P.GILState_Release(g);
        *status = fmi2OK;
        return 1;
    }
    r = slot != NULL && slot->fn != P.None ? P.Object_CallObject(slot->fn, NULL) : NULL;
    if (r == NULL || r == P.None) {
        ok = 0;
    } else {
        for (i = 0; ok && i < nvr; i++) {
            PyObj *item = nvr == 1 ? r : P.Tuple_GetItem(r, (shim_ssize_t)i); /* borrowed */
            ok = fast_store(kind, item, value, i);
        }
    }
    fast_decref(r);
    if (!ok) /* a reader changes nothing: pythonfmu's path answers (and logs) */
        P.Err_Clear();
    else
        fast_drain(s);
    P.GILState_Release(g);
    if (ok)
        *status = fmi2OK;
    return ok;
}

/* Inputs checked and set in C (Port.inputs): what the glue's one-pass input writer
 * (fast.py write_inputs) and its _after_put do when every value passes. 1 if
 * answered (*status set); 0 (maybe with some values set, which the glue sets
 * again) for the slot's fallback, the glue's own path, which checks, refuses and
 * logs: the phase is not the stepComplete constant, a value is not finite or
 * outside its input's declared range, or an attribute could not be set. */
static int fast_set_inputs(ShimInstance *s, int kind, const FastSlot *slot, const void *value,
                           const char *name, fmi2Status *status)
{
    PyObj *v, *refresh, *r, *error, *what;
    size_t i;
    int ok;
    if (!fast_step_complete(s))
        return 0;
    for (i = 0; i < slot->nvr; i++) {
        double x = kind == FAST_SET_REAL ? ((const fmi2Real *)value)[i]
                                         : (double)((const fmi2Integer *)value)[i];
        if (!isfinite(x) || x < slot->lo[i] || x > slot->hi[i])
            return 0;
    }
    for (i = 0; i < slot->nvr; i++) {
        v = kind == FAST_SET_REAL ? P.Float_FromDouble(((const fmi2Real *)value)[i])
                                  : P.Long_FromLong(((const fmi2Integer *)value)[i]);
        ok = v != NULL && P.Object_SetAttr(s->fast.model, slot->names[i], v) == 0;
        fast_decref(v);
        if (!ok) {
            P.Err_Clear();
            return 0;
        }
    }
    /* _after_put in stepComplete: the model's refresh_outputs if it has one (an
     * error other than AttributeError leaves getattr(model, name, None), and the
     * glue, as on the Python path: fast_raised) */
    refresh = P.Object_GetAttr(s->fast.model, N.refresh_outputs);
    if (refresh == NULL) {
        if (!P.Err_ExceptionMatches(*P.Exc_AttributeError)) {
            *status = fast_raised(s, name);
            return 1;
        }
        P.Err_Clear();
    } else {
        r = P.Object_CallObject(refresh, NULL);
        P.DecRef(refresh);
        if (r == NULL) { /* logged as _after_put logs it */
            error = fast_exception();
            what = P.Unicode_FromString(FAST_KIND_NAME[kind]);
            r = error != NULL && what != NULL
                    ? P.Object_CallMethodObjArgs(s->fast.port, N.refresh_failed, what, error, NULL)
                    : NULL;
            fast_decref(what);
            fast_decref(error);
            if (r == NULL) {
                *status = fast_raised(s, name);
                return 1;
            }
        }
        P.DecRef(r);
    }
    if (P.Object_SetAttr(s->fast.slave, N.inputs_changed, P.False_) != 0)
        P.Err_Clear();
    *status = fmi2OK;
    return 1;
}

/* fmi2SetReal / fmi2SetInteger: 1 if answered (*status set), 0 for pythonfmu's path */
static int fast_set(ShimInstance *s, int kind, const fmi2ValueReference vr[], size_t nvr,
                    const void *value, fmi2Status *status, const char *name)
{
    FastSlot *slot;
    PyObj *values, *args, *r = NULL;
    size_t i;
    int g, answered = 0;
    if (!s->fast.on || nvr == 0)
        return 0;
    g = P.GILState_Ensure();
    slot = fast_lookup(s, kind, vr, nvr);
    if (slot != NULL && slot->names != NULL && fast_set_inputs(s, kind, slot, value, name, status)) {
        answered = 1;
    } else if (slot != NULL && slot->fn != P.None) {
        values = P.Tuple_New((shim_ssize_t)nvr);
        for (i = 0; values != NULL && i < nvr; i++)
            P.Tuple_SetItem(values, (shim_ssize_t)i,
                            kind == FAST_SET_REAL ? P.Float_FromDouble(((const fmi2Real *)value)[i])
                                                  : P.Long_FromLong(((const fmi2Integer *)value)[i]));
        args = P.Tuple_New(1);
        if (values != NULL && args != NULL) {
            P.Tuple_SetItem(args, 0, values); /* steals */
            values = NULL;
            r = P.Object_CallObject(slot->fn, args);
            if (r == NULL) {
                *status = fast_raised(s, name);
                answered = 1;
            } else {
                answered = P.Object_IsTrue(r) == 1; /* False: nothing changed */
                if (answered)
                    *status = fmi2OK;
            }
        }
        fast_decref(values);
        fast_decref(args);
        fast_decref(r);
    }
    P.Err_Clear();
    if (answered)
        fast_drain(s);
    P.GILState_Release(g);
    return answered;
}

/* The common fmi2DoStep in C: what the glue's do_step does when none of its checks
 * has anything to say: the slave in the stepComplete constant, t and h finite,
 * h > 0, h the step size it has already checked (refusal and warning asked for
 * it: _checked_step, which a parameter set or a restored state clears), t the
 * FMU's time within do_step's tolerance, the step's end not past the stop
 * limit, no fault armed (fault_time < 0). Then the model's advance, the FMU's
 * time moved on; an exception from advance is handled by Port.step_failed as
 * do_step handles it. 1 if done (*status set), 0 for the glue's do_step, which
 * checks again, refuses and logs. Every value is read from the slave at each
 * call: nothing is cached here that Python could change. */
static int fast_quick_step(ShimInstance *s, double t, double h, fmi2Status *status)
{
    PyObj *pt, *ph, *r, *end, *error;
    double checked, now, limit, fault;
    int ok;
    if (!(h > 0.0 && h < INFINITY && t > -INFINITY && t < INFINITY))
        return 0;
    if (!fast_step_complete(s))
        return 0;
    if (!fast_float(s->fast.slave, N.checked_step, &checked) || checked != h)
        return 0;
    /* the same expressions as do_step's, in the same order: the same doubles */
    if (!fast_float(s->fast.slave, N.time, &now) || fabs(t - now) > 1e-6 * h + 1e-12 * fabs(now))
        return 0;
    if (!fast_float(s->fast.slave, N.stop_limit, &limit) || t + h > limit)
        return 0;
    if (!fast_float(s->fast.model, N.fault_time, &fault) || fault >= 0.0)
        return 0;
    pt = P.Float_FromDouble(t);
    ph = P.Float_FromDouble(h);
    r = pt != NULL && ph != NULL ? P.Object_CallMethodObjArgs(s->fast.model, N.advance, pt, ph, NULL)
                                 : NULL;
    if (r != NULL) {
        P.DecRef(r);
        end = P.Float_FromDouble(t + h);
        ok = end != NULL && P.Object_SetAttr(s->fast.slave, N.time, end) == 0;
        fast_decref(end);
        r = ok ? P.True_ : NULL;
        if (r != NULL)
            P.IncRef(r);
    }
    if (r == NULL) {
        error = fast_exception();
        r = error != NULL && pt != NULL
                ? P.Object_CallMethodObjArgs(s->fast.port, N.step_failed, pt, error, NULL)
                : NULL;
        fast_decref(error);
    }
    fast_decref(pt);
    fast_decref(ph);
    if (r == NULL) {
        *status = fast_raised(s, "fmi2DoStep");
    } else {
        *status = P.Object_IsTrue(r) == 1 ? fmi2OK : fmi2Discard;
        P.DecRef(r);
    }
    return 1;
}

/* fmi2DoStep: 1 if answered (*status set) */
static int fast_step(ShimInstance *s, double t, double h, fmi2Status *status)
{
    PyObj *args, *r = NULL;
    int g, answered = 1;
    if (!s->fast.on)
        return 0;
    g = P.GILState_Ensure();
    if (!fast_quick_step(s, t, h, status)) {
        args = P.Tuple_New(2);
        if (args == NULL) {
            answered = 0;
        } else {
            P.Tuple_SetItem(args, 0, P.Float_FromDouble(t));
            P.Tuple_SetItem(args, 1, P.Float_FromDouble(h));
            r = P.Object_CallObject(s->fast.step, args);
            if (r == NULL) {
                *status = fast_raised(s, "fmi2DoStep");
            } else {
                /* as pythonfmu: do_step's False is fmi2Discard */
                *status = P.Object_IsTrue(r) == 1 ? fmi2OK : fmi2Discard;
            }
            fast_decref(r);
            fast_decref(args);
        }
    }
    P.Err_Clear();
    if (answered)
        fast_drain(s);
    P.GILState_Release(g);
    return answered;
}
#else
static void fast_forget(void) {}
static void fast_take(ShimInstance *s) { (void)s; }
static void fast_release(ShimInstance *s) { (void)s; }
#endif /* SHIM_FAST */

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
    char resources[4096], why[1200];

    if (functions == NULL)
        return NULL; /* FMI 2.0 requires the callbacks; nothing to log with */
    if (instanceName == NULL) {
        instantiate_log(functions, "", "fmi2Instantiate: the instance name is NULL "
                        "(FMI 2.0 requires a name)");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        instantiate_log(functions, instanceName, "fmi2Instantiate: fmuType %d requested; this "
                        "FMU supports co-simulation only (fmi2CoSimulation = 1)", (int)fmuType);
        return NULL;
    }
    if (!guid_matches(fmuGUID)) {
        instantiate_log(functions, instanceName,
                        "fmi2Instantiate: the GUID given by the host (%.100s) does not match this "
                        "FMU's binary (binaries/" SHIM_PLATFORM "/guid.txt): the modelDescription "
                        "and the binary belong to different builds",
                        fmuGUID ? fmuGUID : "NULL");
        return NULL;
    }
    if (!resource_path(fmuResourceLocation, resources, sizeof resources, why, sizeof why)) {
        instantiate_log(functions, instanceName, "fmi2Instantiate: %s", why);
        return NULL;
    }
    if (!acquire_inner()) {
        instantiate_log(functions, instanceName, "fmi2Instantiate: %s", g_load_error);
        return NULL;
    }
    s = (ShimInstance *)calloc(1, sizeof *s);
    if (s == NULL) {
        host_log(functions, instanceName, fmi2Error, NULL, "out of memory");
        release_inner();
        return NULL;
    }
    s->host = *functions;
    s->host_logging_on = loggingOn ? 1 : 0;
    s->worst = fmi2OK;
    s->name = strdup(instanceName);
    s->guid_hash = fnv1a(fmuGUID);
    s->own.logger = shim_logger;
    s->own.allocateMemory = calloc;
    s->own.freeMemory = free;
    s->own.stepFinished = NULL;
    s->own.componentEnvironment = s; /* the shim logger finds the instance */

    fast_forget();
    s->inner = g_inner.Instantiate(instanceName, fmuType, fmuGUID, resources, &s->own, visible,
                                   fmi2True);
    if (s->inner != NULL)
        fast_take(s);
    if (s->inner == NULL) {
        failure = s->worst >= fmi2Error ? s->worst : fmi2Error;
        shim_log(s, failure, "fmi2Instantiate: the Python slave could not be instantiated; "
                 SHIM_NEEDS);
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
    size_t i;
    if (s == NULL)
        return;
    if (s->inner_fatal) {
        /* Deliberate leak: after fmi2Fatal pythonfmu has already released the
         * slave's Python objects, and its fmi2FreeInstance would touch them
         * again (use-after-free).  The inner component keeps a pointer to
         * s->own and s, so the shim struct is leaked together with it, and
         * the inner library stays loaded for good. */
        lock_global();
        g_keep_loaded = 1;
        unlock_global();
        release_inner();
        return;
    }
    s->worst = fmi2OK;
    fast_release(s); /* before pythonfmu drops the slave */
    for (i = 0; i < s->n_states; i++) /* states the host did not free */
        g_inner.FreeFMUstate(s->inner, &s->states[i]);
    free(s->states);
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
    ShimInstance *s = begin_call(c, "fmi2ExitInitializationMode");
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    st = end_call(s, g_inner.ExitInitializationMode(s->inner), "fmi2ExitInitializationMode");
    if (st <= fmi2Warning)
        s->initialized = 1;
    return st;
}

SHIM_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { FORWARD0(Terminate, c); }

/* pythonfmu re-creates the slave object: the fast path takes the new one */
SHIM_EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    ShimInstance *s = begin_call(c, "fmi2Reset");
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    fast_release(s);
    fast_forget();
    st = end_call(s, g_inner.Reset(s->inner), "fmi2Reset");
    if (st <= fmi2Warning)
        s->initialized = 0; /* back to instantiated */
    if (!s->dead)
        fast_take(s);
    return st;
}

#define GETTER(fn, type)                                                                 \
    SHIM_EXPORT fmi2Status fmi2##fn(fmi2Component c, const fmi2ValueReference vr[],     \
                                    size_t nvr, type value[])                           \
    {                                                                                    \
        ShimInstance *s = begin_call(c, "fmi2" #fn);                                     \
        if (s == NULL)                                                                   \
            return fmi2Error;                                                            \
        CHECK_ARRAYS(s, "fmi2" #fn, vr, nvr, value);                                     \
        return end_call(s, g_inner.fn(s->inner, vr, nvr, value), "fmi2" #fn);           \
    }

#ifdef SHIM_FAST
/* the hot accessors try the fast path first (see "Fast path") */
#define FAST_ACCESSOR(fn, type, try_fast)                                                \
    SHIM_EXPORT fmi2Status fmi2##fn(fmi2Component c, const fmi2ValueReference vr[],     \
                                    size_t nvr, type value[])                           \
    {                                                                                    \
        ShimInstance *s = begin_call(c, "fmi2" #fn);                                     \
        fmi2Status st;                                                                   \
        if (s == NULL)                                                                   \
            return fmi2Error;                                                            \
        CHECK_ARRAYS(s, "fmi2" #fn, vr, nvr, value);                                     \
        if (try_fast)                                                                    \
            return end_call(s, st, "fmi2" #fn);                                          \
        return end_call(s, g_inner.fn(s->inner, vr, nvr, value), "fmi2" #fn);           \
    }
FAST_ACCESSOR(GetReal, fmi2Real, fast_get(s, FAST_GET_REAL, vr, nvr, value, &st))
FAST_ACCESSOR(GetInteger, fmi2Integer, fast_get(s, FAST_GET_INTEGER, vr, nvr, value, &st))
FAST_ACCESSOR(SetReal, const fmi2Real, fast_set(s, FAST_SET_REAL, vr, nvr, value, &st, "fmi2SetReal"))
FAST_ACCESSOR(SetInteger, const fmi2Integer,
              fast_set(s, FAST_SET_INTEGER, vr, nvr, value, &st, "fmi2SetInteger"))
#else
GETTER(GetReal, fmi2Real)
GETTER(GetInteger, fmi2Integer)
GETTER(SetReal, const fmi2Real)
GETTER(SetInteger, const fmi2Integer)
#endif
GETTER(GetBoolean, fmi2Boolean)
GETTER(GetString, fmi2String)
GETTER(SetBoolean, const fmi2Boolean)

SHIM_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[],
                                     size_t nvr, const fmi2String value[])
{
    ShimInstance *s = begin_call(c, "fmi2SetString");
    size_t i;
    if (s == NULL)
        return fmi2Error;
    CHECK_ARRAYS(s, "fmi2SetString", vr, nvr, value);
    for (i = 0; i < nvr; i++) {
        /* pythonfmu decodes with Py_BuildValue("s"): NULL on bad UTF-8, then
         * a NULL list item and fmi2Fatal (issue 10) */
        if (value[i] == NULL) {
            shim_log(s, fmi2Error, "fmi2SetString: value %zu (value reference %u) is NULL", i,
                     vr[i]);
            return fmi2Error;
        }
        if (!valid_utf8((const unsigned char *)value[i])) {
            shim_log(s, fmi2Error, "fmi2SetString: value %zu (value reference %u) is not valid "
                     "UTF-8; FMI 2.0 strings are UTF-8", i, vr[i]);
            return fmi2Error;
        }
    }
    return end_call(s, g_inner.SetString(s->inner, vr, nvr, value), "fmi2SetString");
}

/* A new state from the inner replaces the one the host passes in *FMUstate
 * (FMI 2.0 2.1.8: a non-NULL *FMUstate is a state to be reused); pythonfmu
 * overwrote the pointer and leaked the old state (+65 to +167 MiB per 50 000
 * calls, issue 10). */
static fmi2Status adopt_state(ShimInstance *s, fmi2FMUstate fresh, fmi2FMUstate *FMUstate,
                              const char *fn)
{
    int old = *FMUstate != NULL ? state_index(s, *FMUstate) : -1;
    if (!state_add(s, fresh)) {
        g_inner.FreeFMUstate(s->inner, &fresh);
        shim_log(s, fmi2Error, "%s: out of memory", fn);
        return fmi2Error;
    }
    if (old >= 0) {
        fmi2FMUstate previous = *FMUstate;
        state_remove(s, old);
        g_inner.FreeFMUstate(s->inner, &previous);
    }
    *FMUstate = fresh;
    return fmi2OK;
}

static int known_state(ShimInstance *s, fmi2FMUstate st, const char *fn)
{
    if (st != NULL && state_index(s, st) >= 0)
        return 1;
    shim_log(s, fmi2Error, "%s: %s FMU state (not one this instance handed out, or already freed)",
             fn, st == NULL ? "a NULL" : "an unknown");
    return 0;
}

/* *FMUstate must be NULL or a state of this instance (to be replaced) */
static int check_target(ShimInstance *s, fmi2FMUstate *FMUstate, const char *fn)
{
    if (FMUstate == NULL) {
        shim_log(s, fmi2Error, "%s: FMUstate is a NULL pointer", fn);
        return 0;
    }
    if (*FMUstate != NULL && state_index(s, *FMUstate) < 0) {
        shim_log(s, fmi2Error, "%s: *FMUstate is neither NULL nor a state of this instance", fn);
        return 0;
    }
    return 1;
}

/* the inner made `fresh` with status st: hand it out, or drop it on failure */
static fmi2Status finish_new_state(ShimInstance *s, fmi2Status st, fmi2FMUstate fresh,
                                   fmi2FMUstate *FMUstate, const char *fn)
{
    if (fresh == NULL)
        return st > fmi2Error ? st : fmi2Error;
    if (st >= fmi2Error) {
        if (!s->dead)
            g_inner.FreeFMUstate(s->inner, &fresh);
        return st;
    }
    return adopt_state(s, fresh, FMUstate, fn) == fmi2OK ? st : fmi2Error;
}

SHIM_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ShimInstance *s = begin_call(c, "fmi2GetFMUstate");
    fmi2FMUstate fresh = NULL;
    fmi2Status st;
    if (s == NULL || !check_target(s, FMUstate, "fmi2GetFMUstate"))
        return fmi2Error;
    st = end_call(s, g_inner.GetFMUstate(s->inner, &fresh), "fmi2GetFMUstate");
    return finish_new_state(s, st, fresh, FMUstate, "fmi2GetFMUstate");
}

SHIM_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ShimInstance *s = begin_call(c, "fmi2SetFMUstate");
    if (s == NULL)
        return fmi2Error;
    if (!known_state(s, FMUstate, "fmi2SetFMUstate"))
        return fmi2Error;
    return end_call(s, g_inner.SetFMUstate(s->inner, FMUstate), "fmi2SetFMUstate");
}

SHIM_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ShimInstance *s = begin_call(c, "fmi2FreeFMUstate");
    int i;
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    if (FMUstate == NULL || *FMUstate == NULL)
        return fmi2OK; /* FMI 2.0: a NULL state is ignored */
    i = state_index(s, *FMUstate);
    if (i < 0) {
        shim_log(s, fmi2Error, "fmi2FreeFMUstate: an unknown FMU state (not one this instance "
                 "handed out, or already freed)");
        return fmi2Error;
    }
    state_remove(s, i);
    st = end_call(s, g_inner.FreeFMUstate(s->inner, FMUstate), "fmi2FreeFMUstate");
    *FMUstate = NULL; /* FMI 2.0 2.1.8; pythonfmu leaves it dangling */
    return st;
}

SHIM_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate,
                                                  size_t *size)
{
    ShimInstance *s = begin_call(c, "fmi2SerializedFMUstateSize");
    size_t inner = 0;
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    if (size == NULL) {
        shim_log(s, fmi2Error, "fmi2SerializedFMUstateSize: size is a NULL pointer");
        return fmi2Error;
    }
    if (!known_state(s, FMUstate, "fmi2SerializedFMUstateSize"))
        return fmi2Error;
    st = end_call(s, g_inner.SerializedFMUstateSize(s->inner, FMUstate, &inner),
                  "fmi2SerializedFMUstateSize");
    if (st < fmi2Error)
        *size = inner + STATE_HEADER;
    return st;
}

SHIM_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                             fmi2Byte serializedState[], size_t size)
{
    ShimInstance *s = begin_call(c, "fmi2SerializeFMUstate");
    size_t inner = 0;
    unsigned char *out = (unsigned char *)serializedState;
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    if (!known_state(s, FMUstate, "fmi2SerializeFMUstate"))
        return fmi2Error;
    st = end_call(s, g_inner.SerializedFMUstateSize(s->inner, FMUstate, &inner),
                  "fmi2SerializeFMUstate");
    if (st >= fmi2Error)
        return st;
    if (serializedState == NULL || size < inner + STATE_HEADER) {
        shim_log(s, fmi2Error, "fmi2SerializeFMUstate: the buffer holds %zu bytes, the state "
                 "needs %zu (fmi2SerializedFMUstateSize)", size, inner + STATE_HEADER);
        return fmi2Error;
    }
    s->worst = fmi2OK;
    /* exactly `inner` bytes: pythonfmu copies `size` bytes from its own buffer */
    st = end_call(s, g_inner.SerializeFMUstate(s->inner, FMUstate, serializedState + STATE_HEADER,
                                               inner), "fmi2SerializeFMUstate");
    if (st >= fmi2Error)
        return st;
    memcpy(out, STATE_MAGIC, 8);
    put64(out + 8, s->guid_hash);
    put64(out + 16, (uint64_t)inner);
    {
        uint32_t crc = crc32_of(out + STATE_HEADER, inner);
        int i;
        for (i = 0; i < 4; i++) out[24 + i] = (unsigned char)(crc >> (8 * i));
        memset(out + 28, 0, 4);
    }
    return st;
}

SHIM_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c,
                                               const fmi2Byte serializedState[],
                                               size_t size, fmi2FMUstate *FMUstate)
{
    ShimInstance *s = begin_call(c, "fmi2DeSerializeFMUstate");
    const unsigned char *in = (const unsigned char *)serializedState;
    fmi2FMUstate fresh = NULL;
    uint64_t len;
    uint32_t crc = 0;
    fmi2Status st;
    int i;
    if (s == NULL || !check_target(s, FMUstate, "fmi2DeSerializeFMUstate"))
        return fmi2Error;
    if (serializedState == NULL || size < STATE_HEADER || memcmp(in, STATE_MAGIC, 8) != 0) {
        shim_log(s, fmi2Error, "fmi2DeSerializeFMUstate: %zu bytes that are not an FMU state "
                 "serialized by this FMU (fmi2SerializeFMUstate)", serializedState ? size : 0);
        return fmi2Error;
    }
    if (get64(in + 8) != s->guid_hash) {
        shim_log(s, fmi2Error, "fmi2DeSerializeFMUstate: the state was serialized by another FMU "
                 "(GUID differs)");
        return fmi2Error;
    }
    len = get64(in + 16);
    if (len != size - STATE_HEADER) {
        shim_log(s, fmi2Error, "fmi2DeSerializeFMUstate: %zu bytes given, the state says %llu: "
                 "truncated or padded", size, (unsigned long long)(len + STATE_HEADER));
        return fmi2Error;
    }
    for (i = 3; i >= 0; i--) crc = (crc << 8) | in[24 + i];
    if (crc != crc32_of(in + STATE_HEADER, (size_t)len)) {
        shim_log(s, fmi2Error, "fmi2DeSerializeFMUstate: the serialized state is corrupted "
                 "(CRC-32 mismatch)");
        return fmi2Error;
    }
    st = end_call(s, g_inner.DeSerializeFMUstate(s->inner, serializedState + STATE_HEADER,
                                                 (size_t)len, &fresh), "fmi2DeSerializeFMUstate");
    return finish_new_state(s, st, fresh, FMUstate, "fmi2DeSerializeFMUstate");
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
#ifdef SHIM_FAST
    ShimInstance *s = begin_call(c, "fmi2DoStep");
    fmi2Status st;
    if (s == NULL)
        return fmi2Error;
    if (fast_step(s, currentCommunicationPoint, communicationStepSize, &st))
        st = end_call(s, st, "fmi2DoStep");
    else
        st = end_call(s, g_inner.DoStep(s->inner, currentCommunicationPoint, communicationStepSize,
                                        noSetFMUStatePriorToCurrentPoint), "fmi2DoStep");
    /* fmi2LastSuccessfulTime from the status the host gets (the glue refuses a step by
     * logging an error, which end_call turns into fmi2Error: pythonfmu, which records it
     * from do_step's return, would take a refused step for a successful one): the end of
     * a step that succeeded, the start of a discarded one; a refused or failed step
     * (fmi2Error) leaves it where it was */
    if (st <= fmi2Warning || st == fmi2Discard) {
        s->fast.stepped = 1;
        s->fast.last_ok_end = st == fmi2Discard ? currentCommunicationPoint
                                                : currentCommunicationPoint + communicationStepSize;
    }
    return st;
#else
    FORWARD(DoStep, c, currentCommunicationPoint, communicationStepSize,
            noSetFMUStatePriorToCurrentPoint);
#endif
}

SHIM_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { FORWARD0(CancelStep, c); }

enum { INQUIRY_GetStatus, INQUIRY_GetRealStatus, INQUIRY_GetIntegerStatus,
       INQUIRY_GetBooleanStatus, INQUIRY_GetStringStatus };
static fmi2Status fast_status(ShimInstance *s, int inquiry, fmi2StatusKind k, void *value,
                              fmi2Status st);

#define STATUS_GETTER(fn, type)                                                          \
    SHIM_EXPORT fmi2Status fmi2##fn(fmi2Component c, const fmi2StatusKind k, type *value) \
    {                                                                                    \
        ShimInstance *s = begin_call(c, "fmi2" #fn);                                     \
        if (s == NULL)                                                                   \
            return fmi2Error;                                                            \
        if (value == NULL) {                                                             \
            shim_log(s, fmi2Error, "fmi2" #fn ": value is a NULL pointer");              \
            return fmi2Error;                                                            \
        }                                                                                \
        if (!s->initialized) { /* pythonfmu 0.7.0 answers fmi2OK in every state */       \
            shim_log(s, fmi2Error, "fmi2" #fn ": not allowed before "                    \
                     "fmi2ExitInitializationMode (FMI 2.0 section 4.2.4: status "          \
                     "inquiries belong to stepComplete, stepFailed and terminated)");     \
            return fmi2Error;                                                            \
        }                                                                                \
        return fast_status(s, INQUIRY_##fn, k, value,                                    \
                           end_call(s, g_inner.fn(s->inner, k, value), "fmi2" #fn));     \
    }

/* The two inquiries pythonfmu's C++ layer answers from its own record of the steps
 * (which never sees a fast step, and takes a step the glue refused for a successful
 * one) are answered here from the shim's record (fmi2DoStep, both paths).
 * fmi2LastSuccessfulTime: the end of the last step that succeeded (the start of a
 * discarded one); fmi2Terminated: false (a discarded step is not a request to end
 * the simulation; pythonfmu latched it to true for the instance's life, fmi2Reset
 * included). */
static fmi2Status fast_status(ShimInstance *s, int inquiry, fmi2StatusKind k, void *value,
                              fmi2Status st)
{
#ifdef SHIM_FAST
    if (st <= fmi2Warning && s->fast.stepped && value != NULL) {
        if (inquiry == INQUIRY_GetRealStatus && k == fmi2LastSuccessfulTime)
            *(fmi2Real *)value = s->fast.last_ok_end;
        else if (inquiry == INQUIRY_GetBooleanStatus && k == fmi2Terminated)
            *(fmi2Boolean *)value = fmi2False;
    }
#else
    (void)s; (void)inquiry; (void)k; (void)value;
#endif
    return st;
}

STATUS_GETTER(GetStatus, fmi2Status)
STATUS_GETTER(GetRealStatus, fmi2Real)
STATUS_GETTER(GetIntegerStatus, fmi2Integer)
STATUS_GETTER(GetBooleanStatus, fmi2Boolean)
STATUS_GETTER(GetStringStatus, fmi2String)
