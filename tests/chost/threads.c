/* A threaded C host (tests/chost/test_threads.py): each thread dlopens one FMU's binary,
 * waits at a barrier so that the first fmi2Instantiate of every thread happens at once,
 * then, REPS times: instantiate, set one input, set up, initialize, STEPS steps of 0.1 s
 * each followed by fmi2GetReal of one output, terminate, free.
 *
 *   threads THREADS REPS STEPS DIR ID GUID OUT_VR IN_VR IN_VALUE [DIR ID GUID ...]
 *
 * Thread k runs FMU k modulo the number of FMUs given.  stdout: one line per thread and
 * repetition, "thread K fmu ID rep R status S value Y" (S: the worst status of the
 * repetition, Y: the output after the last step, %.17g); "END" when every thread joined.
 * Exit status 0 only if every call of every thread returned fmi2OK. */
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_host.h"

#define MAX_THREADS 16

typedef struct {
    const char *dir, *id, *guid;
    fmi2ValueReference vr, in_vr;
    double in_value;
} Fmu;

typedef struct {
    const Fmu *fmu;
    int k, reps, steps, failed;
} Job;

static pthread_barrier_t start;
static pthread_mutex_t out_lock = PTHREAD_MUTEX_INITIALIZER;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list ap;
    (void)env;
    if (status < 1)
        return;
    pthread_mutex_lock(&out_lock);
    fprintf(stderr, "[%d] %s %s: ", status, name ? name : "?", category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
    pthread_mutex_unlock(&out_lock);
}

static int worst(int a, int b) { return a > b ? a : b; }

static void *run(void *arg)
{
    Job *job = (Job *)arg;
    const Fmu *f = job->fmu;
    char path[4096], location[4200];
    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    void *lib;
    int rep, i;

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", f->dir, f->id);
    snprintf(location, sizeof location, "file://%s/resources", f->dir);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    pthread_barrier_wait(&start); /* every thread's first fmi2Instantiate at once */
    if (lib == NULL) {
        fprintf(stderr, "thread %d: dlopen %s: %s\n", job->k, path, dlerror());
        job->failed = 1;
        return NULL;
    }
    {
        InstantiateFn instantiate = (InstantiateFn)dlsym(lib, "fmi2Instantiate");
        SetupFn setup = (SetupFn)dlsym(lib, "fmi2SetupExperiment");
        SetRealFn set = (SetRealFn)dlsym(lib, "fmi2SetReal");
        ModeFn enter = (ModeFn)dlsym(lib, "fmi2EnterInitializationMode");
        ModeFn leave = (ModeFn)dlsym(lib, "fmi2ExitInitializationMode");
        ModeFn terminate = (ModeFn)dlsym(lib, "fmi2Terminate");
        DoStepFn step = (DoStepFn)dlsym(lib, "fmi2DoStep");
        GetRealFn get = (GetRealFn)dlsym(lib, "fmi2GetReal");
        FreeFn release = (FreeFn)dlsym(lib, "fmi2FreeInstance");
        for (rep = 0; rep < job->reps; rep++) {
            char name[64];
            double y = 0.0;
            int status;
            fmi2Component c;
            snprintf(name, sizeof name, "t%d_%d", job->k, rep);
            c = instantiate(name, 1 /* fmi2CoSimulation */, f->guid, location, &callbacks, 0, 0);
            if (c == NULL) {
                fprintf(stderr, "thread %d: fmi2Instantiate returned NULL\n", job->k);
                job->failed = 1;
                break;
            }
            status = set(c, &f->in_vr, 1, &f->in_value);
            status = worst(status, setup(c, 0, 0.0, 0.0, 0, 0.0));
            status = worst(status, enter(c));
            status = worst(status, leave(c));
            for (i = 0; i < job->steps; i++) {
                status = worst(status, step(c, i * 0.1, 0.1, 1));
                status = worst(status, get(c, &f->vr, 1, &y));
            }
            status = worst(status, terminate(c));
            release(c);
            if (status != 0)
                job->failed = 1;
            pthread_mutex_lock(&out_lock);
            printf("thread %d fmu %s rep %d status %d value %.17g\n", job->k, f->id, rep, status, y);
            fflush(stdout);
            pthread_mutex_unlock(&out_lock);
        }
    }
    return NULL;
}

int main(int argc, char **argv)
{
    Fmu fmus[MAX_THREADS];
    Job jobs[MAX_THREADS];
    pthread_t threads[MAX_THREADS];
    int n, reps, steps, nfmu = 0, k, failed = 0;

    if (argc < 10 || (argc - 4) % 6 != 0) {
        fprintf(stderr, "usage: %s THREADS REPS STEPS DIR ID GUID OUT_VR IN_VR IN_VALUE [...]\n",
                argv[0]);
        return 2;
    }
    n = atoi(argv[1]);
    reps = atoi(argv[2]);
    steps = atoi(argv[3]);
    if (n < 1 || n > MAX_THREADS || reps < 1 || steps < 0) {
        fprintf(stderr, "THREADS must be 1..%d, REPS >= 1, STEPS >= 0\n", MAX_THREADS);
        return 2;
    }
    for (k = 4; k + 5 < argc && nfmu < MAX_THREADS; k += 6, nfmu++) {
        fmus[nfmu].dir = argv[k];
        fmus[nfmu].id = argv[k + 1];
        fmus[nfmu].guid = argv[k + 2];
        fmus[nfmu].vr = (fmi2ValueReference)strtoul(argv[k + 3], NULL, 10);
        fmus[nfmu].in_vr = (fmi2ValueReference)strtoul(argv[k + 4], NULL, 10);
        fmus[nfmu].in_value = strtod(argv[k + 5], NULL);
    }
    pthread_barrier_init(&start, NULL, (unsigned)n);
    for (k = 0; k < n; k++) {
        jobs[k].fmu = &fmus[k % nfmu];
        jobs[k].k = k;
        jobs[k].reps = reps;
        jobs[k].steps = steps;
        jobs[k].failed = 0;
        pthread_create(&threads[k], NULL, run, &jobs[k]);
    }
    for (k = 0; k < n; k++) {
        pthread_join(threads[k], NULL);
        failed |= jobs[k].failed;
    }
    pthread_barrier_destroy(&start);
    printf("END\n");
    return failed ? 1 : 0;
}
