/* C-level conformance checks of one shimmed FMU (a pythonfmu FMU with fmi_shim),
 * in a process without Python until the shim finds one.  One check per run:
 *
 *   conformance DIR MODEL_ID GUID CHECK [ARGS]
 *     uri URI          instantiate with this resource location ("NULL" = NULL);
 *                      prints "instance" or "null"
 *     null-name        a NULL instance name; prints "instance" or "null"
 *     utf8 VR          fmi2SetString of bad UTF-8, then of "error"; prints statuses,
 *                      then steps once ("step S")
 *     states N         N x fmi2GetFMUstate into one pointer; prints RSS (KiB)
 *                      after N/10 and after N, and FreeFMUstate's effect on the pointer
 *     cycles N         N x instantiate + free; RSS after N/10 and after N
 *     deserialize      garbage, truncated, empty, bit-flipped bytes, then a valid
 *                      round trip; prints each status, then steps once
 *     fatal KIND_VR TIME_VR   fault_kind = "fatal" at t = 0: doStep gives fmi2Fatal;
 *                      then every call; prints each status
 *     reload           instance A, dlclose + dlopen the binary (as ecos does), instance
 *                      B, step both, free A then B
 * Exit 0 when the run completed (the test judges the printed statuses).
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#pragma GCC diagnostic ignored "-Wformat-truncation"

#include "fmi2_host.h"

typedef struct {
    fmi2Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *,
                                 fmi2Boolean, fmi2Boolean);
    void (*free_instance)(fmi2Component);
    fmi2Status (*setup)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*enter)(fmi2Component);
    fmi2Status (*exit_)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*reset)(fmi2Component);
    fmi2Status (*get_real)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*set_real)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*set_string)(fmi2Component, const fmi2ValueReference *, size_t, const char *const *);
    fmi2Status (*do_step)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*get_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*set_state)(fmi2Component, fmi2FMUstate);
    fmi2Status (*free_state)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*state_size)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serialize)(fmi2Component, fmi2FMUstate, char *, size_t);
    fmi2Status (*deserialize)(fmi2Component, const char *, size_t, fmi2FMUstate *);
} Api;

static int messages;
static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list args;
    (void)env;
    messages++;
    fprintf(stderr, "[%s] %s status %d: ", name ? name : "(null)", category ? category : "", status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}

static Callbacks callbacks = {logger, calloc, free, NULL, NULL};
static char binary[4200], resources[4200], guid[256];

#define SYM(lib, field, name)                                                        \
    do {                                                                             \
        void *s_ = dlsym(lib, name);                                                 \
        if (s_ == NULL) { fprintf(stderr, "missing %s\n", name); exit(2); }          \
        memcpy(&api->field, &s_, sizeof s_);                                         \
    } while (0)

static void *load(Api *api)
{
    void *lib = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) { fprintf(stderr, "dlopen: %s\n", dlerror()); exit(2); }
    SYM(lib, instantiate, "fmi2Instantiate");
    SYM(lib, free_instance, "fmi2FreeInstance");
    SYM(lib, setup, "fmi2SetupExperiment");
    SYM(lib, enter, "fmi2EnterInitializationMode");
    SYM(lib, exit_, "fmi2ExitInitializationMode");
    SYM(lib, terminate, "fmi2Terminate");
    SYM(lib, reset, "fmi2Reset");
    SYM(lib, get_real, "fmi2GetReal");
    SYM(lib, set_real, "fmi2SetReal");
    SYM(lib, set_string, "fmi2SetString");
    SYM(lib, do_step, "fmi2DoStep");
    SYM(lib, get_state, "fmi2GetFMUstate");
    SYM(lib, set_state, "fmi2SetFMUstate");
    SYM(lib, free_state, "fmi2FreeFMUstate");
    SYM(lib, state_size, "fmi2SerializedFMUstateSize");
    SYM(lib, serialize, "fmi2SerializeFMUstate");
    SYM(lib, deserialize, "fmi2DeSerializeFMUstate");
    return lib;
}

static long rss_kib(void)
{
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f != NULL) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2)
            resident = 0;
        fclose(f);
    }
    return resident * 4;
}

static fmi2Component make(Api *api, const char *name)
{
    fmi2Component c = api->instantiate(name, 1, guid, resources, &callbacks, 0, 0);
    if (c == NULL) { fprintf(stderr, "instantiate failed\n"); exit(3); }
    return c;
}

static void start(Api *api, fmi2Component c)
{
    if (api->setup(c, 0, 0.0, 0.0, 0, 0.0) || api->enter(c) || api->exit_(c)) {
        fprintf(stderr, "initialization failed\n");
        exit(3);
    }
}

int main(int argc, char **argv)
{
    Api api_, *api = &api_;
    const char *check;
    fmi2Component c;
    void *lib;

    if (argc < 5) { fprintf(stderr, "usage: conformance DIR MODEL_ID GUID CHECK [ARGS]\n"); return 2; }
    snprintf(binary, sizeof binary, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(resources, sizeof resources, "file://%s/resources", argv[1]);
    snprintf(guid, sizeof guid, "%s", argv[3]);
    check = argv[4];
    lib = load(api);

    if (strcmp(check, "uri") == 0 && argc == 6) {
        const char *uri = strcmp(argv[5], "NULL") == 0 ? NULL : argv[5];
        c = api->instantiate("uri", 1, guid, uri, &callbacks, 0, 0);
        printf("%s\n", c ? "instance" : "null");
        if (c) {
            start(api, c);
            printf("step %d\n", api->do_step(c, 0.0, 0.1, 1));
            api->free_instance(c);
        }
    } else if (strcmp(check, "null-name") == 0) {
        c = api->instantiate(NULL, 1, guid, resources, &callbacks, 0, 0);
        printf("%s\n", c ? "instance" : "null");
        if (c)
            api->free_instance(c);
    } else if (strcmp(check, "utf8") == 0 && argc == 6) {
        fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[5]);
        const char *bad[] = {"\xff\xfe", "abc\xc3", "\xc0\xaf", "\xed\xa0\x80"};
        const char *good = "error";
        size_t i;
        c = make(api, "utf8");
        if (api->setup(c, 0, 0.0, 0.0, 0, 0.0) || api->enter(c))
            return 3;
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++)
            printf("bad %d\n", api->set_string(c, &vr, 1, &bad[i]));
        printf("good %d\n", api->set_string(c, &vr, 1, &good));
        printf("exit %d\n", api->exit_(c));
        printf("step %d\n", api->do_step(c, 0.0, 0.1, 1));
        api->terminate(c);
        api->free_instance(c);
    } else if (strcmp(check, "states") == 0 && argc == 6) {
        long n = atol(argv[5]), k, warm = 0;
        fmi2FMUstate state = NULL;
        int failures = 0;
        c = make(api, "states");
        start(api, c);
        for (k = 1; k <= n; k++) {
            if (api->get_state(c, &state) != 0)
                failures++;
            if (k == n / 10)
                warm = rss_kib();
        }
        printf("rss_warm %ld\nrss_end %ld\nfailures %d\n", warm, rss_kib(), failures);
        printf("set %d\n", api->set_state(c, state));
        printf("free %d\n", api->free_state(c, &state));
        printf("pointer_after_free %s\n", state == NULL ? "NULL" : "dangling");
        printf("free_null %d\n", api->free_state(c, &state));
        api->terminate(c);
        api->free_instance(c);
    } else if (strcmp(check, "cycles") == 0 && argc == 6) {
        long n = atol(argv[5]), k, warm = 0;
        for (k = 1; k <= n; k++) {
            c = make(api, "cycle");
            start(api, c);
            if (api->do_step(c, 0.0, 0.1, 1) != 0)
                return 3;
            api->terminate(c);
            api->free_instance(c);
            if (k == n / 10)
                warm = rss_kib();
        }
        printf("rss_warm %ld\nrss_end %ld\n", warm, rss_kib());
    } else if (strcmp(check, "deserialize") == 0) {
        fmi2FMUstate state = NULL, back = NULL;
        size_t size = 0;
        char *bytes, garbage[64];
        c = make(api, "deser");
        start(api, c);
        memset(garbage, 'x', sizeof garbage);
        printf("garbage %d\n", api->deserialize(c, garbage, sizeof garbage, &back));
        printf("empty %d\n", api->deserialize(c, garbage, 0, &back));
        printf("null %d\n", api->deserialize(c, NULL, 0, &back));
        if (api->get_state(c, &state) || api->state_size(c, state, &size))
            return 3;
        bytes = malloc(size);
        if (bytes == NULL || api->serialize(c, state, bytes, size))
            return 3;
        printf("truncated %d\n", api->deserialize(c, bytes, size / 2, &back));
        bytes[size - 3] ^= 0x5a;
        printf("corrupted %d\n", api->deserialize(c, bytes, size, &back));
        bytes[size - 3] ^= 0x5a;
        printf("valid %d\n", api->deserialize(c, bytes, size, &back));
        printf("set_valid %d\n", api->set_state(c, back));
        printf("step %d\n", api->do_step(c, 0.0, 0.1, 1));
        free(bytes);
        api->free_state(c, &state);
        api->free_state(c, &back);
        api->terminate(c);
        api->free_instance(c);
    } else if (strcmp(check, "fatal") == 0 && argc == 7) {
        fmi2ValueReference kind_vr = (fmi2ValueReference)atoi(argv[5]);
        fmi2ValueReference time_vr = (fmi2ValueReference)atoi(argv[6]);
        const char *fatal = "fatal";
        double zero = 0.0, value = 0.0;
        fmi2FMUstate state = NULL;
        int before;
        c = make(api, "fatal");
        if (api->setup(c, 0, 0.0, 0.0, 0, 0.0) || api->enter(c) ||
            api->set_string(c, &kind_vr, 1, &fatal) || api->set_real(c, &time_vr, 1, &zero) ||
            api->exit_(c))
            return 3;
        printf("step %d\n", api->do_step(c, 0.0, 0.1, 1));
        before = messages;
        printf("after get_real %d\n", api->get_real(c, &time_vr, 1, &value));
        printf("after set_real %d\n", api->set_real(c, &time_vr, 1, &zero));
        printf("after do_step %d\n", api->do_step(c, 0.1, 0.1, 1));
        printf("after get_state %d\n", api->get_state(c, &state));
        printf("after reset %d\n", api->reset(c));
        printf("after setup %d\n", api->setup(c, 0, 0.0, 0.0, 0, 0.0));
        printf("after terminate %d\n", api->terminate(c));
        printf("dead_messages %d\n", messages - before);
        api->free_instance(c);
    } else if (strcmp(check, "reload") == 0) {
        fmi2Component a, b;
        a = make(api, "a");
        start(api, a);
        dlclose(lib);
        lib = load(api);
        b = make(api, "b");
        start(api, b);
        printf("step_a %d\nstep_b %d\n", api->do_step(a, 0.0, 0.1, 1), api->do_step(b, 0.0, 0.1, 1));
        api->terminate(a);
        api->free_instance(a);
        api->terminate(b);
        api->free_instance(b);
        printf("freed\n");
    } else {
        fprintf(stderr, "unknown check %s\n", check);
        return 2;
    }
    fflush(stdout);
    dlclose(lib);
    return 0;
}
