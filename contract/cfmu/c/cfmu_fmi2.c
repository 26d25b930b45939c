/* FMI 2.0 API of the shared glue (thin: see cfmu_glue.c): co-simulation and/or
 * model exchange (MODEL_INTERFACES), with event indicators and the model's event
 * iteration when its config.h switches them on. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "cfmu_glue.h"

typedef struct {
    cfmu_t g;
    fmi2CallbackFunctions cb;
} fmu2;

static void log_fmi2(void *ctx, int status, const char *category, const char *message) {
    fmu2 *f = ctx;
    if (!f->cb.logger) return;
    /* the logger treats the message as a printf format: neutralise '%' */
    char safe[MODEL_MSG + 160];
    size_t i = 0;
    for (; message[i] && i + 1 < sizeof safe; i++) safe[i] = message[i] == '%' ? '#' : message[i];
    safe[i] = 0;
    f->cb.logger(f->cb.componentEnvironment, f->g.name, (fmi2Status)status, category, safe);
}

#define F ((fmu2 *)c)
#define CHECK_C(c) do { if (!(c)) return fmi2Error; } while (0)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    (void)n; (void)categories;
    CHECK_C(c);
    F->g.logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions) return NULL;
    const int type_ok = (fmuType == fmi2CoSimulation && (MODEL_INTERFACES & CFMU_CS)) ||
                        (fmuType == fmi2ModelExchange && (MODEL_INTERFACES & CFMU_ME));
    if (!type_ok || !fmuGUID || strcmp(fmuGUID, MODEL_TOKEN) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              !type_ok ? (fmuType == fmi2CoSimulation ? MODEL_NAME ": co-simulation is not offered"
                                                                      : MODEL_NAME ": model exchange is not offered")
                                       : MODEL_NAME ": GUID does not match this binary");
        return NULL;
    }
    fmu2 *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->cb = *functions;
    if (cfmu_init(&f->g, instanceName, loggingOn, log_fmi2, f) >= CFMU_ERROR) {
        free(f);
        return NULL;
    }
    return f;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK_C(c);
    if (F->g.mode != MODE_INSTANTIATED) return fmi2Error;
    F->g.t_start = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { CHECK_C(c); return (fmi2Status)cfmu_enter_init(&F->g, F->g.t_start); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { CHECK_C(c); return (fmi2Status)cfmu_exit_init(&F->g); }
fmi2Status fmi2Terminate(fmi2Component c) { CHECK_C(c); return (fmi2Status)cfmu_terminate(&F->g); }
fmi2Status fmi2Reset(fmi2Component c) { CHECK_C(c); return (fmi2Status)cfmu_reset(&F->g); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_get(&F->g, vr, n, 'r', value, NULL, n);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_get(&F->g, vr, n, 'i', NULL, value, n);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_get(&F->g, vr, n, 'b', NULL, value, n);  /* fmi2Boolean is int */
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_get_strings(&F->g, vr, n, value);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_set(&F->g, vr, n, 'r', value, NULL, n);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_set(&F->g, vr, n, 'i', NULL, value, n);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_set(&F->g, vr, n, 'b', NULL, value, n);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    CHECK_C(c);
    return (fmi2Status)cfmu_set_strings(&F->g, vr, n, value);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { CHECK_C(c); return (fmi2Status)cfmu_get_state(&F->g, s); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { CHECK_C(c); return (fmi2Status)cfmu_set_state(&F->g, s); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; if (s) cfmu_free_state(s); return fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size) {
    (void)s; CHECK_C(c);
    *size = cfmu_serialized_size();
    return fmi2OK;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte data[], size_t size) {
    CHECK_C(c);
    return (fmi2Status)cfmu_serialize(&F->g, s, (unsigned char *)data, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte data[], size_t size, fmi2FMUstate *s) {
    CHECK_C(c);
    return (fmi2Status)cfmu_deserialize(&F->g, (const unsigned char *)data, size, s);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    CHECK_C(c);
    cfmu_logf(&F->g, CFMU_ERROR, "directional derivatives are not provided");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    CHECK_C(c);
    cfmu_logf(&F->g, CFMU_ERROR, "input derivatives are not supported (canInterpolateInputs = false)");
    return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)n; (void)order; (void)value;
    CHECK_C(c);
    cfmu_logf(&F->g, CFMU_ERROR, "output derivatives are not provided (maxOutputDerivativeOrder = 0)");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_C(c);
    return (fmi2Status)cfmu_do_step(&F->g, t, h);
}
fmi2Status fmi2CancelStep(fmi2Component c) { CHECK_C(c); return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; CHECK_C(c); return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_C(c);
    if (s == fmi2LastSuccessfulTime) { *value = model_time(&F->g); return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; CHECK_C(c); return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK_C(c);
    if (s == fmi2Terminated) { *value = F->g.terminating ? fmi2True : fmi2False; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; CHECK_C(c); return fmi2Discard;
}

/* --- model exchange: MODEL_NX continuous states, MODEL_NZ event indicators and
 * the model's event iteration (MODEL_EVENTS; without it nothing changes at events) --- */
#if MODEL_INTERFACES & CFMU_ME
#define CHECK_NX(n) do { if ((n) != MODEL_NX) { cfmu_logf(&F->g, CFMU_ERROR, "%zu continuous states asked for, " MODEL_NAME " has %d", (size_t)(n), MODEL_NX); return fmi2Error; } } while (0)
fmi2Status fmi2EnterEventMode(fmi2Component c) { CHECK_C(c); return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    CHECK_C(c);
    cfmu_event_info e;
    int st = cfmu_event_update(&F->g, &e);
    info->newDiscreteStatesNeeded = e.needed ? fmi2True : fmi2False;
    info->terminateSimulation = e.terminate ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = e.values_changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = e.next_time_defined ? fmi2True : fmi2False;
    info->nextEventTime = e.next_time_defined ? e.next_time : 0.0;
    return (fmi2Status)st;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { CHECK_C(c); return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_C(c);
    *enterEventMode = *terminateSimulation = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { CHECK_C(c); model_set_time(&F->g, t); return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    CHECK_C(c); CHECK_NX(n); return (fmi2Status)model_set_states(&F->g, x);
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    CHECK_C(c); CHECK_NX(n); return (fmi2Status)model_derivatives(&F->g, dx);
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    CHECK_C(c); return (fmi2Status)cfmu_event_indicators(&F->g, z, n);
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    CHECK_C(c); CHECK_NX(n); return (fmi2Status)model_get_states(&F->g, x);
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    CHECK_C(c); CHECK_NX(n); for (size_t k = 0; k < n; k++) x[k] = 1.0; return fmi2OK;
}
#endif
