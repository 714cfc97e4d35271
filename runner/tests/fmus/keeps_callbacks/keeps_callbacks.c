/* A minimal FMI 2.0 Co-Simulation unit for the runner's tests that does what FMI 2.0 allows
 * and several exporters do: it keeps the `fmi2CallbackFunctions *` it was instantiated with
 * (it does not copy the struct) and logs through it from fmi2DoStep and fmi2FreeInstance.
 * Its memory comes from the master's allocateMemory. A master whose callback struct does not
 * outlive the instance makes it call through a dangling pointer.
 *
 * Variables: y (output, vr 0) = the time at the end of the last step; fail_at (parameter,
 * vr 1): from this communication point on, fmi2DoStep logs an error and returns fmi2Error. */

#include <stddef.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef int fmi2Boolean;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    const fmi2CallbackFunctions *functions; /* kept, not copied */
    char name[64];
    double y;
    double fail_at;
} Unit;

static void say(Unit *u, fmi2Status status, const char *category, const char *format, double v) {
    u->functions->logger(u->functions->componentEnvironment, u->name, status, category, format, v);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, int type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *functions,
                                     fmi2Boolean visible, fmi2Boolean logging_on) {
    Unit *u;
    (void)type; (void)guid; (void)resources; (void)visible; (void)logging_on;
    if (functions == NULL || functions->logger == NULL || functions->allocateMemory == NULL ||
        functions->freeMemory == NULL || name == NULL) {
        return NULL;
    }
    u = (Unit *)functions->allocateMemory(1, sizeof(Unit));
    if (u == NULL) {
        return NULL;
    }
    u->functions = functions;
    strncpy(u->name, name, sizeof u->name - 1);
    u->fail_at = 1e300;
    return u;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Unit *u = (Unit *)c;
    if (u == NULL) {
        return;
    }
    say(u, fmi2OK, "logAll", "freeing the instance at t = %g", u->y);
    u->functions->freeMemory(u);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Unit *)c)->y = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real value[]) {
    Unit *u = (Unit *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 0) value[i] = u->y;
        else if (vr[i] == 1) value[i] = u->fail_at;
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real value[]) {
    Unit *u = (Unit *)c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == 1) u->fail_at = value[i];
        else return fmi2Error;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                const fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Unit *u = (Unit *)c;
    (void)no_prior;
    if (t >= u->fail_at - 1e-9) {
        say(u, fmi2Error, "logStatusError", "boom: asked to fail at t = %.3f", t);
        return fmi2Error;
    }
    say(u, fmi2OK, "logAll", "stepped to t = %.3f", t + h);
    u->y = t + h;
    return fmi2OK;
}

/* The rest of the FMI 2.0 Co-Simulation API, which every unit exports: not supported here. */
typedef void *fmi2FMUstate;
typedef char fmi2Byte;
typedef int fmi2StatusKind;
#define UNSUPPORTED(unused) { (void)c; return fmi2Error; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) UNSUPPORTED(reset)
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED(0) }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; UNSUPPORTED(0) }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED(0) }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                          fmi2FMUstate *s) {
    (void)s; (void)b; (void)n; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer order[],
                                              const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer order[],
                                               fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) UNSUPPORTED(0)
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind k, fmi2Status *v) {
    (void)k; (void)v; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind k, fmi2Real *v) {
    (void)k; (void)v; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind k, fmi2Integer *v) {
    (void)k; (void)v; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, fmi2StatusKind k, fmi2Boolean *v) {
    (void)k; (void)v; UNSUPPORTED(0)
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind k, fmi2String *v) {
    (void)k; (void)v; UNSUPPORTED(0)
}
