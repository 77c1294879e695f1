/* The master's base steps, many in one call: the compiled twin of cosim/core/algorithms.py.

   cosim/core/batch.py turns a run's step plan (what algorithms.py calls each base step:
   batched fmi2Set* of each component's inputs gathered from the visible outputs, fmi2DoStep,
   batched fmi2Get* refreshing the visible outputs) into a list of operations with the FMUs'
   C function pointers, value-reference arrays and buffers that cosim/core/instance.py made
   (the same ones the Python path calls through ctypes), and this file runs up to N base
   steps of that list without returning to Python. The arithmetic is the Python path's, in
   the same order: t_k = t0 + k h, a step of m h (the last one ends at the stop time), a
   connection's value factor * x + offset, a summed connection 0.0 + term + term ...
   (compiled with -ffp-contract=off: no fused multiply-add, so the results are the Python
   path's to the bit; tests/cosim/core/test_batch.py compares every scenario's CSV).

   What stays in Python: events, conditional events, pacing, progress, interrupts, the CSV
   (this file copies the logged values of each recorded tick into a row buffer) and every
   error: the first call returning a status above fmi2Warning stops the batch, and batch.py
   raises it through the Instance that made the call, as the Python path does.

   The GIL is released for the whole batch (nothing here touches a Python object between
   the first and the last call): an FMU that calls back into Python (fmpy's logger, a
   pythonfmu FMU's shim) takes it itself, as under ctypes, and an FMU whose doStep waits for
   its own threads (a multi-threaded container whose parts log) cannot deadlock on it. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef int (*set_real_t)(void *, const unsigned int *, size_t, const double *);
typedef int (*set_int_t)(void *, const unsigned int *, size_t, const int *);
typedef int (*get_real_t)(void *, const unsigned int *, size_t, double *);
typedef int (*get_int_t)(void *, const unsigned int *, size_t, int *);
typedef int (*do_step_t)(void *, double, double, int);

enum { SET_REAL = 0, SET_INT = 1, STEP = 2, GET_REAL = 3, GET_INT = 4 };
enum { COPY = 0, CONVERT = 1, SUM = 2 };

typedef struct {
    int kind, m, r, instance;   /* done at tick k when (k + r) % m == 0 */
    void *function, *component;
    const unsigned int *vr;
    size_t n;
    void *data;                 /* SET: the value buffer the call reads; GET: where it writes */
    Py_ssize_t gather;          /* SET: index of its first value's gather in gathers */
    int source;                 /* SET_INT: the store its values come from (1 Integer, 2 Boolean) */
} Op;

typedef struct {
    int kind;                   /* COPY: store[index]; CONVERT: factor * store[index] + offset; SUM */
    Py_ssize_t index;           /* into the store of the op's type; SUM: first term in terms */
    Py_ssize_t count;           /* SUM: number of terms */
    double factor, offset;
} Gather;

typedef struct {
    Py_ssize_t index;           /* into the Real store */
    int convert;                /* 0: the value itself */
    double factor, offset;
} Term;

typedef struct {
    PyObject_HEAD
    Op *ops; Py_ssize_t n_ops;
    Gather *gathers; Py_ssize_t n_gathers;
    Term *terms; Py_ssize_t n_terms;
    Py_ssize_t *columns; int *column_store; Py_ssize_t n_columns;  /* logged: store (0 Real, 1 Integer,
                                                                        2 Boolean) and index in it */
    double *reals; int *ints[3]; /* the visible values (the master's C arrays): Real; -, Integer, Boolean */
    double *rows; long long *row_ticks; Py_ssize_t max_rows;
    double t0, h, stop; long long ticks, decimation;
    int n_instances;
    double *instance_time; int *instance_stepped;
    PyObject *keep;             /* the Python objects owning the arrays above */
} Plan;

static void *address(PyObject *item) {
    void *p = PyLong_AsVoidPtr(item);
    return p;
}

static void plan_dealloc(Plan *self) {
    free(self->ops); free(self->gathers); free(self->terms); free(self->columns); free(self->column_store);
    free(self->instance_time); free(self->instance_stepped);
    Py_XDECREF(self->keep);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int fail(const char *what) {
    PyErr_Format(PyExc_ValueError, "batch plan: %s", what);
    return -1;
}

/* Plan(ops, gathers, terms, columns, stores, rows, times, keep)
   ops: tuples (kind, m, r, instance, function, component, vr, n, data, gather, source)
   gathers: tuples (kind, index, count, factor, offset); terms: (index, convert, factor, offset)
   columns: tuples (index, store); stores: addresses of the Real, Integer, Boolean stores (or 0)
   rows: (rows address, row ticks address, max rows); times: (t0, h, stop, ticks, decimation,
   number of instances); keep: anything that owns the memory the addresses point to. */
static int plan_init(Plan *self, PyObject *args, PyObject *kwds) {
    PyObject *ops, *gathers, *terms, *columns, *stores, *rows, *times, *keep;
    if (!PyArg_ParseTuple(args, "O!O!O!O!O!O!O!O", &PyList_Type, &ops, &PyList_Type, &gathers,
                          &PyList_Type, &terms, &PyList_Type, &columns, &PyTuple_Type, &stores,
                          &PyTuple_Type, &rows, &PyTuple_Type, &times, &keep))
        return -1;
    self->n_ops = PyList_GET_SIZE(ops);
    self->n_gathers = PyList_GET_SIZE(gathers);
    self->n_terms = PyList_GET_SIZE(terms);
    self->n_columns = PyList_GET_SIZE(columns);
    self->ops = calloc(self->n_ops + 1, sizeof(Op));
    self->gathers = calloc(self->n_gathers + 1, sizeof(Gather));
    self->terms = calloc(self->n_terms + 1, sizeof(Term));
    self->columns = calloc(self->n_columns + 1, sizeof(Py_ssize_t));
    self->column_store = calloc(self->n_columns + 1, sizeof(int));
    if (!self->ops || !self->gathers || !self->terms || !self->columns || !self->column_store) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < self->n_ops; i++) {
        Op *op = &self->ops[i];
        PyObject *function, *component, *vr, *data;
        if (!PyArg_ParseTuple(PyList_GET_ITEM(ops, i), "iiiiOOOnOni", &op->kind, &op->m, &op->r, &op->instance,
                              &function, &component, &vr, &op->n, &data, &op->gather, &op->source))
            return -1;
        op->function = address(function);
        op->component = address(component);
        op->vr = address(vr);
        op->data = address(data);
        if (PyErr_Occurred())
            return -1;
        if (op->kind < SET_REAL || op->kind > GET_INT || op->m < 1 || !op->function)
            return fail("an operation is not valid");
        if (op->kind != STEP && (!op->vr || !op->data || op->n < 1))
            return fail("an operation has no values");
        if (op->kind == SET_INT && op->source != 1 && op->source != 2)
            return fail("an Integer/Boolean operation has no store");
        if ((op->kind == SET_REAL || op->kind == SET_INT) &&
            (op->gather < 0 || op->gather + (Py_ssize_t)op->n > self->n_gathers))
            return fail("an operation's gathers are out of range");
    }
    for (Py_ssize_t i = 0; i < self->n_gathers; i++) {
        Gather *g = &self->gathers[i];
        if (!PyArg_ParseTuple(PyList_GET_ITEM(gathers, i), "innd" "d", &g->kind, &g->index, &g->count,
                              &g->factor, &g->offset))
            return -1;
        if (g->kind == SUM && (g->index < 0 || g->index + g->count > self->n_terms))
            return fail("a sum's terms are out of range");
    }
    for (Py_ssize_t i = 0; i < self->n_terms; i++) {
        Term *t = &self->terms[i];
        if (!PyArg_ParseTuple(PyList_GET_ITEM(terms, i), "nidd", &t->index, &t->convert, &t->factor, &t->offset))
            return -1;
    }
    for (Py_ssize_t i = 0; i < self->n_columns; i++) {
        if (!PyArg_ParseTuple(PyList_GET_ITEM(columns, i), "ni", &self->columns[i], &self->column_store[i]))
            return -1;
    }
    PyObject *reals, *integers, *booleans, *row_buffer, *row_ticks;
    if (!PyArg_ParseTuple(stores, "OOO", &reals, &integers, &booleans))
        return -1;
    self->reals = address(reals);
    self->ints[0] = NULL;
    self->ints[1] = address(integers);
    self->ints[2] = address(booleans);
    if (!PyArg_ParseTuple(rows, "OOn", &row_buffer, &row_ticks, &self->max_rows))
        return -1;
    self->rows = address(row_buffer);
    self->row_ticks = address(row_ticks);
    if (!PyArg_ParseTuple(times, "dddLLi", &self->t0, &self->h, &self->stop, &self->ticks, &self->decimation,
                          &self->n_instances))
        return -1;
    if (PyErr_Occurred())
        return -1;
    if (self->decimation < 1 || self->ticks < 1 || self->max_rows < 1 || self->n_instances < 1 ||
        !self->rows || !self->row_ticks)
        return fail("its times or row buffer are not valid");
    self->instance_time = calloc(self->n_instances, sizeof(double));
    self->instance_stepped = calloc(self->n_instances, sizeof(int));
    if (!self->instance_time || !self->instance_stepped) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < self->n_ops; i++)
        if (self->ops[i].instance < 0 || self->ops[i].instance >= self->n_instances)
            return fail("an operation's instance is out of range");
    Py_INCREF(keep);
    Py_XSETREF(self->keep, keep);
    return 0;
}

static inline double time_of(const Plan *p, long long tick) {
    return tick == p->ticks ? p->stop : p->t0 + (double)tick * p->h;
}

static inline double gathered(const Plan *p, const Gather *g) {
    if (g->kind == COPY)
        return p->reals[g->index];
    if (g->kind == CONVERT)
        return g->factor * p->reals[g->index] + g->offset;
    double sum = 0.0;  /* Python's sum() of floats: 0.0 + each term, in order */
    for (Py_ssize_t i = 0; i < g->count; i++) {
        const Term *t = &p->terms[g->index + i];
        sum += t->convert ? t->factor * p->reals[t->index] + t->offset : p->reals[t->index];
    }
    return sum;
}

/* run(tick, n) -> (ticks done, rows written, failed op or -1, its status, its time)
   Runs base steps tick, tick + 1, ... (at most n, never past the stop time). */
static PyObject *plan_run(Plan *self, PyObject *args) {
    long long tick, n;
    if (!PyArg_ParseTuple(args, "LL", &tick, &n))
        return NULL;
    if (tick < 0 || n < 0 || tick > self->ticks) {
        PyErr_SetString(PyExc_ValueError, "batch: tick out of range");
        return NULL;
    }
    if (n > self->ticks - tick)
        n = self->ticks - tick;
    if (n > self->max_rows)
        n = self->max_rows;  /* at most one row per tick */
    long long done = 0, rows = 0;
    Py_ssize_t failed = -1;
    int status = 0;
    double failed_time = 0.0;
    memset(self->instance_stepped, 0, sizeof(int) * self->n_instances);
    Py_BEGIN_ALLOW_THREADS
    for (; done < n && failed < 0; done++) {
        long long k = tick + done;
        double t = time_of(self, k);
        for (Py_ssize_t i = 0; i < self->n_ops; i++) {
            Op *op = &self->ops[i];
            if (op->m != 1 && (k + op->r) % op->m != 0)
                continue;
            switch (op->kind) {
            case SET_REAL: {
                double *buffer = op->data;
                for (size_t j = 0; j < op->n; j++)
                    buffer[j] = gathered(self, &self->gathers[op->gather + j]);
                status = ((set_real_t)op->function)(op->component, op->vr, op->n, buffer);
                break;
            }
            case SET_INT: {
                int *buffer = op->data;
                for (size_t j = 0; j < op->n; j++)
                    buffer[j] = self->ints[op->source][self->gathers[op->gather + j].index];
                status = ((set_int_t)op->function)(op->component, op->vr, op->n, buffer);
                break;
            }
            case STEP: {
                double size = k + op->m >= self->ticks ? time_of(self, self->ticks) - t : (double)op->m * self->h;
                status = ((do_step_t)op->function)(op->component, t, size, 1);
                if (status <= 1) {
                    self->instance_time[op->instance] = t + size;
                    self->instance_stepped[op->instance] = 1;
                } else {
                    failed_time = t;
                }
                break;
            }
            case GET_REAL:
                status = ((get_real_t)op->function)(op->component, op->vr, op->n, op->data);
                break;
            case GET_INT:
                status = ((get_int_t)op->function)(op->component, op->vr, op->n, op->data);
                break;
            }
            if (status > 1) {
                failed = i;
                if (op->kind != STEP)
                    failed_time = t;
                break;
            }
        }
        if (failed >= 0)
            break;
        long long next = k + 1;
        if (next % self->decimation == 0 || next == self->ticks) {  /* a row (the time alone if nothing is logged) */
            double *row = self->rows + rows * self->n_columns;
            for (Py_ssize_t c = 0; c < self->n_columns; c++)
                row[c] = self->column_store[c] ? (double)self->ints[self->column_store[c]][self->columns[c]]
                                               : self->reals[self->columns[c]];
            self->row_ticks[rows++] = next;
        }
    }
    Py_END_ALLOW_THREADS
    return Py_BuildValue("(LLnid)", done, rows, failed, status, failed_time);
}

/* stepped() -> for each instance: its time after its last doStep of the last run, or None */
static PyObject *plan_stepped(Plan *self, PyObject *unused) {
    PyObject *out = PyList_New(self->n_instances);
    if (!out)
        return NULL;
    for (int i = 0; i < self->n_instances; i++) {
        PyObject *item = self->instance_stepped[i] ? PyFloat_FromDouble(self->instance_time[i]) : Py_NewRef(Py_None);
        if (!item) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, i, item);
    }
    return out;
}

static PyMethodDef plan_methods[] = {
    {"run", (PyCFunction)plan_run, METH_VARARGS, "run(tick, n) -> (done, rows, failed op, status, time)"},
    {"stepped", (PyCFunction)plan_stepped, METH_NOARGS, "each instance's time after its last doStep, or None"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject PlanType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "cosim.core.native_batch.Plan",
    .tp_basicsize = sizeof(Plan),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "A run's base-step operations, run many steps per call (cosim/core/batch.py)",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)plan_init,
    .tp_dealloc = (destructor)plan_dealloc,
    .tp_methods = plan_methods,
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "native_batch", "The master's base steps in compiled code (cosim/core/batch.py).", -1, NULL,
};

PyMODINIT_FUNC PyInit_native_batch(void) {
    if (PyType_Ready(&PlanType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m)
        return NULL;
    Py_INCREF(&PlanType);
    if (PyModule_AddObject(m, "Plan", (PyObject *)&PlanType) < 0) {
        Py_DECREF(&PlanType);
        Py_DECREF(m);
        return NULL;
    }
    PyModule_AddIntConstant(m, "SET_REAL", SET_REAL);
    PyModule_AddIntConstant(m, "SET_INT", SET_INT);
    PyModule_AddIntConstant(m, "STEP", STEP);
    PyModule_AddIntConstant(m, "GET_REAL", GET_REAL);
    PyModule_AddIntConstant(m, "GET_INT", GET_INT);
    PyModule_AddIntConstant(m, "COPY", COPY);
    PyModule_AddIntConstant(m, "CONVERT", CONVERT);
    PyModule_AddIntConstant(m, "SUM", SUM);
    return m;
}
