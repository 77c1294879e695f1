/* The FMI 2.0 types a plain C host needs (ABI of fmi2TypesPlatform.h / fmi2FunctionTypes.h,
 * "default" platform), shared by the C hosts of tests/chost. */
#ifndef NFAD_FMI2_HOST_H
#define NFAD_FMI2_HOST_H
#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef int fmi2Status;
typedef void (*Logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} Callbacks;

typedef fmi2Component (*InstantiateFn)(const char *, int, const char *, const char *,
                                       const Callbacks *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupFn)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*ModeFn)(fmi2Component);
typedef fmi2Status (*SetRealFn)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*GetRealFn)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetStringFn)(fmi2Component, const fmi2ValueReference *, size_t, const char *const *);
typedef fmi2Status (*DoStepFn)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void (*FreeFn)(fmi2Component);

#endif
