/* A plain C FMI 2.0 co-simulation master: several FMUs in one process, no Python
 * until an FMU's shim finds one.  It runs what a plan file says (written by
 * tests/chost/plan.py from a scenario, e.g. scenarios/course_change.toml), with the
 * algorithm of our Python master (cosim/simulation.py, cosim/algorithms.py:
 * Jacobi): instantiate in order; setup experiment + enter initialization; set
 * parameters and t0 events; read every link source; for each FMU in order: set its
 * linked inputs, exit initialization, read its outputs; then per tick k
 * (t = k h): set all linked inputs, doStep every FMU from t, read all outputs.
 *
 * Plan lines (one item each, fields separated by single spaces; strings last):
 *   fmu DIR MODEL_ID GUID INSTANCE_NAME
 *   real FMU VR VALUE            (set in initialization mode)
 *   string FMU VR VALUE...       (the rest of the line)
 *   link FROM_FMU FROM_VR TO_FMU TO_VR
 *   log FMU VR                   (a column of the output, one row per tick)
 *   run STOP_TIME STEP TICKS
 *   teardown forward|reverse|none   (free order; none: exit with instances alive)
 *   fatal FMU TIME               (expect fmi2Fatal from FMU's step at TIME; no
 *                                 further call into it but fmi2FreeInstance)
 *
 * usage: master PLAN   -> CSV rows "t,v1,v2,..." on stdout; exit 0 on success,
 *        2 bad plan/loading, 3 an FMI call failed.
 */
#include <dlfcn.h>
#include <stdarg.h>
/* paths are bounded by snprintf; a cut path fails to load and says so */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_host.h"


#define MAX_FMUS 8
#define MAX_ITEMS 256

typedef struct {
    char dir[2048], id[256], guid[256], name[256];
    void *lib;
    fmi2Component c;
    InstantiateFn instantiate;
    SetupFn setup;
    ModeFn enter, exit_, terminate;
    SetRealFn set_real;
    GetRealFn get_real;
    SetStringFn set_string;
    DoStepFn do_step;
    FreeFn free_instance;
    int dead;
} Fmu;

typedef struct { int fmu; fmi2ValueReference vr; double value; char text[512]; int is_string; } Setting;
typedef struct { int from, to; fmi2ValueReference from_vr, to_vr; double value; } Link;
typedef struct { int fmu; fmi2ValueReference vr; } Column;

static Fmu fmus[MAX_FMUS];
static int n_fmus;
static Setting settings[MAX_ITEMS];
static int n_settings;
static Link links[MAX_ITEMS];
static int n_links;
static Column columns[MAX_ITEMS];
static int n_columns;
static double stop_time, step;
static long ticks;
static char teardown[32] = "reverse";
static int fatal_fmu = -1;
static double fatal_time = -1.0;

static void logger(void *env, const char *name, fmi2Status status, const char *category,
                   const char *message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s status %d: ", name, category ? category : "", status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}

static Callbacks callbacks = {logger, calloc, free, NULL, NULL};

#define LOAD(f, field, name)                                                   \
    do {                                                                       \
        void *symbol_ = dlsym((f)->lib, name);                                 \
        if (symbol_ == NULL) { fprintf(stderr, "missing %s\n", name); exit(2); } \
        memcpy(&(f)->field, &symbol_, sizeof symbol_);                         \
    } while (0)

static void check(fmi2Status status, const char *what, const Fmu *f)
{
    if (status > 1) { /* above fmi2Warning */
        fprintf(stderr, "%s of %s returned %d\n", what, f->name, status);
        exit(3);
    }
}

static void read_plan(const char *path)
{
    char line[4096];
    FILE *in = fopen(path, "r");
    if (in == NULL) { perror(path); exit(2); }
    while (fgets(line, sizeof line, in) != NULL) {
        line[strcspn(line, "\n")] = '\0';
        if (strncmp(line, "fmu ", 4) == 0) {
            Fmu *f = &fmus[n_fmus++];
            if (n_fmus >= MAX_FMUS || sscanf(line + 4, "%2047s %255s %255s %255s", f->dir, f->id, f->guid, f->name) != 4) {
                fprintf(stderr, "bad plan line: %s\n", line);
                exit(2);
            }
        } else if (strncmp(line, "real ", 5) == 0) {
            Setting *s = &settings[n_settings++];
            sscanf(line + 5, "%d %u %lf", &s->fmu, &s->vr, &s->value);
        } else if (strncmp(line, "string ", 7) == 0) {
            Setting *s = &settings[n_settings++];
            int used = 0;
            sscanf(line + 7, "%d %u %n", &s->fmu, &s->vr, &used);
            snprintf(s->text, sizeof s->text, "%s", line + 7 + used);
            s->is_string = 1;
        } else if (strncmp(line, "link ", 5) == 0) {
            Link *l = &links[n_links++];
            sscanf(line + 5, "%d %u %d %u", &l->from, &l->from_vr, &l->to, &l->to_vr);
        } else if (strncmp(line, "log ", 4) == 0) {
            Column *c = &columns[n_columns++];
            sscanf(line + 4, "%d %u", &c->fmu, &c->vr);
        } else if (strncmp(line, "run ", 4) == 0) {
            sscanf(line + 4, "%lf %lf %ld", &stop_time, &step, &ticks);
        } else if (strncmp(line, "teardown ", 9) == 0) {
            snprintf(teardown, sizeof teardown, "%s", line + 9);
        } else if (strncmp(line, "fatal ", 6) == 0) {
            sscanf(line + 6, "%d %lf", &fatal_fmu, &fatal_time);
        }
    }
    fclose(in);
}

static void read_outputs(int only)
{
    int i;
    for (i = 0; i < n_links; i++) {
        Fmu *f = &fmus[links[i].from];
        if ((only >= 0 && links[i].from != only) || f->dead)
            continue;
        check(f->get_real(f->c, &links[i].from_vr, 1, &links[i].value), "fmi2GetReal", f);
    }
}

static void set_inputs(int only)
{
    int i;
    for (i = 0; i < n_links; i++) {
        Fmu *f = &fmus[links[i].to];
        if ((only >= 0 && links[i].to != only) || f->dead)
            continue;
        check(f->set_real(f->c, &links[i].to_vr, 1, &links[i].value), "fmi2SetReal", f);
    }
}

static void print_row(double t)
{
    int i;
    printf("%.17g", t);
    for (i = 0; i < n_columns; i++) {
        Fmu *f = &fmus[columns[i].fmu];
        double v = 0.0 / 0.0;
        if (!f->dead)
            check(f->get_real(f->c, &columns[i].vr, 1, &v), "fmi2GetReal", f);
        printf(",%.17g", v);
    }
    printf("\n");
}

int main(int argc, char **argv)
{
    char path[4200], uri[4200];
    int i, k;
    long tick;

    if (argc != 2) { fprintf(stderr, "usage: master PLAN\n"); return 2; }
    read_plan(argv[1]);
    for (i = 0; i < n_fmus; i++) {
        Fmu *f = &fmus[i];
        snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", f->dir, f->id);
        f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (f->lib == NULL) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
        LOAD(f, instantiate, "fmi2Instantiate");
        LOAD(f, setup, "fmi2SetupExperiment");
        LOAD(f, enter, "fmi2EnterInitializationMode");
        LOAD(f, exit_, "fmi2ExitInitializationMode");
        LOAD(f, terminate, "fmi2Terminate");
        LOAD(f, set_real, "fmi2SetReal");
        LOAD(f, get_real, "fmi2GetReal");
        LOAD(f, set_string, "fmi2SetString");
        LOAD(f, do_step, "fmi2DoStep");
        LOAD(f, free_instance, "fmi2FreeInstance");
        snprintf(uri, sizeof uri, "file://%s/resources", f->dir);
        f->c = f->instantiate(f->name, 1 /* fmi2CoSimulation */, f->guid, uri, &callbacks, 0, 0);
        if (f->c == NULL) { fprintf(stderr, "fmi2Instantiate of %s failed\n", f->name); return 3; }
    }
    for (i = 0; i < n_fmus; i++) {
        check(fmus[i].setup(fmus[i].c, 0, 0.0, 0.0, 1, stop_time), "fmi2SetupExperiment", &fmus[i]);
        check(fmus[i].enter(fmus[i].c), "fmi2EnterInitializationMode", &fmus[i]);
    }
    for (i = 0; i < n_settings; i++) {
        Setting *s = &settings[i];
        Fmu *f = &fmus[s->fmu];
        if (s->is_string) {
            const char *text = s->text;
            check(f->set_string(f->c, &s->vr, 1, &text), "fmi2SetString", f);
        } else {
            check(f->set_real(f->c, &s->vr, 1, &s->value), "fmi2SetReal", f);
        }
    }
    read_outputs(-1);
    for (i = 0; i < n_fmus; i++) {
        set_inputs(i);
        check(fmus[i].exit_(fmus[i].c), "fmi2ExitInitializationMode", &fmus[i]);
        read_outputs(i);
    }
    print_row(0.0);
    for (tick = 0; tick < ticks; tick++) {
        double t = tick * step;
        double h = tick + 1 == ticks ? stop_time - t : step;
        set_inputs(-1);
        for (i = 0; i < n_fmus; i++) {
            fmi2Status status;
            if (fmus[i].dead)
                continue;
            status = fmus[i].do_step(fmus[i].c, t, h, 1);
            if (i == fatal_fmu && t >= fatal_time - 1e-9) {
                if (status != 4) {
                    fprintf(stderr, "expected fmi2Fatal from %s at %g, got %d\n", fmus[i].name, t, status);
                    return 3;
                }
                fmus[i].dead = 1; /* FMI 2.0 2.1.3: only fmi2FreeInstance from now on */
                fprintf(stderr, "fatal as planned: %s at t = %g\n", fmus[i].name, t);
                continue;
            }
            check(status, "fmi2DoStep", &fmus[i]);
        }
        read_outputs(-1);
        print_row(tick + 1 == ticks ? stop_time : (tick + 1) * step);
    }
    fflush(stdout);
    for (i = 0; i < n_fmus; i++)
        if (!fmus[i].dead)
            check(fmus[i].terminate(fmus[i].c), "fmi2Terminate", &fmus[i]);
    if (strcmp(teardown, "none") == 0) {
        fprintf(stderr, "exit with the instances alive\n");
        return 0;
    }
    for (k = 0; k < n_fmus; k++) {
        i = strcmp(teardown, "forward") == 0 ? k : n_fmus - 1 - k;
        fmus[i].free_instance(fmus[i].c);
        dlclose(fmus[i].lib);
    }
    fprintf(stderr, "freed and unloaded in %s order\n", teardown);
    return 0;
}
