/* FMI 3.0 API of the shared glue (thin: see cfmu_glue.c): co-simulation, model
 * exchange and/or scheduled execution (MODEL_INTERFACES); Float64 (scalars and
 * arrays), Int32 and Boolean variables, and UInt64, String and Binary ones when
 * the model's config.h switches them on. The FMI 3 API must export every
 * function; the ones a model cannot serve return fmi3Error with a log message. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "cfmu_glue.h"

typedef struct {
    cfmu_t g;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
} fmu3;

static void log3(void *ctx, int status, const char *category, const char *message) {
    fmu3 *f = ctx;
    if (!f->logger) return;
    /* the FMI 3 callback carries no instance name: put it in the message */
    char text[MODEL_MSG + 320];
    snprintf(text, sizeof text, "%s: %s", f->g.name, message);
    f->logger(f->env, (fmi3Status)status, category, text);
}

#define F ((fmu3 *)instance)
#define CHECK_I do { if (!instance) return fmi3Error; } while (0)
#define UNSUPPORTED(what) do { CHECK_I; cfmu_logf(&F->g, CFMU_ERROR, "%s is not supported by " MODEL_NAME, what); return fmi3Error; } while (0)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t n, const fmi3String categories[]) {
    (void)n; (void)categories;
    CHECK_I;
    F->g.logging = loggingOn;
    return fmi3OK;
}

static fmi3Instance instantiate(fmi3String instanceName, fmi3String token, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    if (!token || strcmp(token, MODEL_TOKEN) != 0) {
        if (logMessage)
            logMessage(env, fmi3Error, "logStatusError", MODEL_NAME ": instantiation token does not match this binary");
        return NULL;
    }
    fmu3 *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->env = env;
    f->logger = logMessage;
    if (cfmu_init(&f->g, instanceName, loggingOn, log3, f) >= CFMU_ERROR) {
        free(f);
        return NULL;
    }
    return f;
}

/* an interface the model does not offer: NULL, with one line */
static fmi3Instance not_offered(fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage, const char *what) {
    if (logMessage) {
        char text[160];
        snprintf(text, sizeof text, MODEL_NAME ": %s is not offered", what);
        logMessage(env, fmi3Error, "logStatusError", text);
    }
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String token, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    if (!(MODEL_INTERFACES & CFMU_ME)) return not_offered(env, logMessage, "model exchange");
    return instantiate(instanceName, token, loggingOn, env, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)required; (void)nRequired;
    (void)intermediateUpdate;
    if (!(MODEL_INTERFACES & CFMU_CS)) return not_offered(env, logMessage, "co-simulation");
    if (eventModeUsed) {
        if (logMessage)
            logMessage(env, fmi3Error, "logStatusError", MODEL_NAME ": event mode is not supported (hasEventMode = false)");
        return NULL;
    }
    return instantiate(instanceName, token, loggingOn, env, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String token, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    /* input clocks only: no output clock to announce, no preemption (one partition at a time) */
    (void)resourcePath; (void)visible; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (!(MODEL_INTERFACES & CFMU_SE)) return not_offered(env, logMessage, "scheduled execution");
    return instantiate(instanceName, token, loggingOn, env, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK_I;
    return (fmi3Status)cfmu_enter_init(&F->g, startTime);
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { CHECK_I; return (fmi3Status)cfmu_exit_init(&F->g); }
fmi3Status fmi3Terminate(fmi3Instance instance) { CHECK_I; return (fmi3Status)cfmu_terminate(&F->g); }
fmi3Status fmi3Reset(fmi3Instance instance) { CHECK_I; return (fmi3Status)cfmu_reset(&F->g); }

/* --- variable access: Float64 (scalars and arrays), Int32, Boolean --- */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t n) {
    CHECK_I;
    return (fmi3Status)cfmu_get(&F->g, vr, nvr, 'r', values, NULL, n);
}
fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t n) {
    CHECK_I;
    return (fmi3Status)cfmu_set(&F->g, vr, nvr, 'r', values, NULL, n);
}
/* Int32 and Boolean are scalars, one int each in the glue (fmi3Boolean is a bool) */
#define INT_ACCESS(T, NAME, KIND, FROM_INT)                                                                    \
    fmi3Status fmi3Get##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, T values[], size_t n) { \
        CHECK_I;                                                                                               \
        if (n != nvr) { cfmu_logf(&F->g, CFMU_ERROR, "Get" #NAME ": scalars only (nValues = nValueReferences)"); return fmi3Error; } \
        for (size_t i = 0; i < nvr; i++) {                                                                     \
            int v = 0;                                                                                         \
            fmi3Status s = (fmi3Status)cfmu_get(&F->g, vr + i, 1, KIND, NULL, &v, 1);                          \
            if (s != fmi3OK) return s;                                                                         \
            values[i] = FROM_INT;                                                                              \
        }                                                                                                      \
        return fmi3OK;                                                                                         \
    }                                                                                                          \
    fmi3Status fmi3Set##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t n) { \
        CHECK_I;                                                                                               \
        if (n != nvr) { cfmu_logf(&F->g, CFMU_ERROR, "Set" #NAME ": scalars only (nValues = nValueReferences)"); return fmi3Error; } \
        for (size_t i = 0; i < nvr; i++) {                                                                     \
            int v = (int)values[i];                                                                            \
            fmi3Status s = (fmi3Status)cfmu_set(&F->g, vr + i, 1, KIND, NULL, &v, 1);                          \
            if (s != fmi3OK) return s;                                                                         \
        }                                                                                                      \
        return fmi3OK;                                                                                         \
    }
INT_ACCESS(fmi3Int32, Int32, 'i', (fmi3Int32)v)
INT_ACCESS(fmi3Boolean, Boolean, 'b', v != 0)

#define NO_VARS_GET(T, NAME) \
    fmi3Status fmi3Get##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, T values[], size_t n) { \
        (void)vr; (void)values; (void)n; CHECK_I; if (nvr == 0) return fmi3OK; UNSUPPORTED("Get" #NAME " (no such variables)"); }
#define NO_VARS_SET(T, NAME) \
    fmi3Status fmi3Set##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const T values[], size_t n) { \
        (void)vr; (void)values; (void)n; CHECK_I; if (nvr == 0) return fmi3OK; UNSUPPORTED("Set" #NAME " (no such variables)"); }
NO_VARS_GET(fmi3Float32, Float32) NO_VARS_SET(fmi3Float32, Float32)
NO_VARS_GET(fmi3Int8, Int8) NO_VARS_SET(fmi3Int8, Int8)
NO_VARS_GET(fmi3UInt8, UInt8) NO_VARS_SET(fmi3UInt8, UInt8)
NO_VARS_GET(fmi3Int16, Int16) NO_VARS_SET(fmi3Int16, Int16)
NO_VARS_GET(fmi3UInt16, UInt16) NO_VARS_SET(fmi3UInt16, UInt16)
NO_VARS_GET(fmi3UInt32, UInt32) NO_VARS_SET(fmi3UInt32, UInt32)
NO_VARS_GET(fmi3Int64, Int64) NO_VARS_SET(fmi3Int64, Int64)

/* UInt64, String and Binary: scalars, through the glue's typed loops (nValues = nValueReferences) */
#define SCALARS_ONLY(NAME) do { CHECK_I; if (n != nvr) { cfmu_logf(&F->g, CFMU_ERROR, #NAME ": scalars only (nValues = nValueReferences)"); return fmi3Error; } } while (0)
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 values[], size_t n) {
    SCALARS_ONLY(GetUInt64);
    return (fmi3Status)cfmu_get_uint64(&F->g, vr, nvr, (unsigned long long *)values);
}
fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 values[], size_t n) {
    SCALARS_ONLY(SetUInt64);
    return (fmi3Status)cfmu_set_uint64(&F->g, vr, nvr, (const unsigned long long *)values);
}
fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t n) {
    SCALARS_ONLY(GetString);
    return (fmi3Status)cfmu_get_strings(&F->g, vr, nvr, values);
}
fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[], size_t n) {
    SCALARS_ONLY(SetString);
    return (fmi3Status)cfmu_set_strings(&F->g, vr, nvr, values);
}
fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t sizes[],
                         fmi3Binary values[], size_t n) {
    SCALARS_ONLY(GetBinary);
    return (fmi3Status)cfmu_get_binaries(&F->g, vr, nvr, sizes, values);
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                         const fmi3Binary values[], size_t n) {
    SCALARS_ONLY(SetBinary);
    return (fmi3Status)cfmu_set_binaries(&F->g, vr, nvr, sizes, values);
}
/* clocks tick only in scheduled execution (fmi3ActivateModelPartition), never in event mode */
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)values; CHECK_I; if (nvr == 0) return fmi3OK; UNSUPPORTED("GetClock (no output clocks)");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)values; CHECK_I; if (nvr == 0) return fmi3OK; UNSUPPORTED("SetClock (input clocks tick through fmi3ActivateModelPartition)");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n) {
    (void)vr; (void)n; UNSUPPORTED("GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t e[],
                                       fmi3ValueReference i[], size_t o[], fmi3DependencyKind k[], size_t n) {
    (void)dependent; (void)e; (void)i; (void)o; (void)k; (void)n; UNSUPPORTED("GetVariableDependencies");
}

/* --- FMU state --- */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *s) { CHECK_I; return (fmi3Status)cfmu_get_state(&F->g, s); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState s) { CHECK_I; return (fmi3Status)cfmu_set_state(&F->g, s); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *s) { (void)instance; if (s) cfmu_free_state(s); return fmi3OK; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState s, size_t *size) {
    (void)s; CHECK_I; *size = cfmu_serialized_size(); return fmi3OK;
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState s, fmi3Byte data[], size_t size) {
    CHECK_I; return (fmi3Status)cfmu_serialize(&F->g, s, data, size);
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte data[], size_t size, fmi3FMUState *s) {
    CHECK_I; return (fmi3Status)cfmu_deserialize(&F->g, data, size, s);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference u[], size_t nu,
                                        const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns,
                                        fmi3Float64 sens[], size_t nsens) {
    (void)u; (void)nu; (void)k; (void)nk; (void)s; (void)ns; (void)sens; (void)nsens;
    UNSUPPORTED("GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference u[], size_t nu,
                                    const fmi3ValueReference k[], size_t nk, const fmi3Float64 s[], size_t ns,
                                    fmi3Float64 sens[], size_t nsens) {
    (void)u; (void)nu; (void)k; (void)nk; (void)s; (void)ns; (void)sens; (void)nsens;
    UNSUPPORTED("GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { CHECK_I; return (fmi3Status)cfmu_enter_config(&F->g); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { CHECK_I; return (fmi3Status)cfmu_exit_config(&F->g); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 iv[], fmi3IntervalQualifier q[]) {
    (void)vr; (void)n; (void)iv; (void)q; UNSUPPORTED("clocks");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 c[], fmi3UInt64 r[], fmi3IntervalQualifier q[]) {
    (void)vr; (void)n; (void)c; (void)r; (void)q; UNSUPPORTED("clocks");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]) {
    (void)vr; (void)n; (void)s; UNSUPPORTED("clocks");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]) {
    (void)vr; (void)n; (void)c; (void)r; UNSUPPORTED("clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 iv[]) {
    (void)vr; (void)n; (void)iv; UNSUPPORTED("clocks");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    (void)vr; (void)n; (void)c; (void)r; UNSUPPORTED("clocks");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n, const fmi3Float64 s[]) {
    (void)vr; (void)n; (void)s; UNSUPPORTED("clocks");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 c[], const fmi3UInt64 r[]) {
    (void)vr; (void)n; (void)c; (void)r; UNSUPPORTED("clocks");
}

/* --- model exchange: MODEL_NX continuous states, MODEL_NZ event indicators and
 * the model's event iteration (MODEL_EVENTS; without it nothing changes at events) --- */
#if MODEL_INTERFACES & CFMU_ME
#define CHECK_NX(n) do { if ((n) != MODEL_NX) { cfmu_logf(&F->g, CFMU_ERROR, "%zu continuous states asked for, " MODEL_NAME " has %d", (size_t)(n), MODEL_NX); return fmi3Error; } } while (0)
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { CHECK_I; return fmi3OK; }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { CHECK_I; return fmi3OK; }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *needed, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextEventDefined, fmi3Float64 *nextEventTime) {
    CHECK_I;
    cfmu_event_info e;
    int st = cfmu_event_update(&F->g, &e);
    *needed = e.needed ? fmi3True : fmi3False;
    *terminate = e.terminate ? fmi3True : fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = e.values_changed ? fmi3True : fmi3False;
    *nextEventDefined = e.next_time_defined ? fmi3True : fmi3False;
    *nextEventTime = e.next_time_defined ? e.next_time : 0.0;
    return (fmi3Status)st;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { CHECK_I; return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_I;
    *enterEventMode = *terminateSimulation = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 t) { CHECK_I; model_set_time(&F->g, t); return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n) {
    CHECK_I; CHECK_NX(n); return (fmi3Status)model_set_states(&F->g, x);
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 d[], size_t n) {
    CHECK_I; CHECK_NX(n); return (fmi3Status)model_derivatives(&F->g, d);
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 e[], size_t n) {
    CHECK_I; return (fmi3Status)cfmu_event_indicators(&F->g, e, n);
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) {
    CHECK_I; CHECK_NX(n); return (fmi3Status)model_get_states(&F->g, x);
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) {
    CHECK_I; CHECK_NX(n); for (size_t k = 0; k < n; k++) x[k] = 1.0; return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { CHECK_I; *n = MODEL_NZ; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { CHECK_I; *n = MODEL_NX; return fmi3OK; }
#else
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { UNSUPPORTED("event mode"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { UNSUPPORTED("EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *c,
                                    fmi3Boolean *d, fmi3Boolean *e, fmi3Float64 *f) {
    (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; UNSUPPORTED("UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean a, fmi3Boolean *b, fmi3Boolean *c) {
    (void)a; (void)b; (void)c; UNSUPPORTED("model exchange");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 t) { (void)t; UNSUPPORTED("model exchange"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n) { (void)x; (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 d[], size_t n) { (void)d; (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 e[], size_t n) { (void)e; (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) { (void)x; (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n) { (void)x; (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { (void)n; UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { (void)n; UNSUPPORTED("model exchange"); }
#endif

/* --- co-simulation --- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { CHECK_I; return fmi3OK; }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 order[], fmi3Float64 values[], size_t n) {
    (void)vr; (void)nvr; (void)order; (void)values; (void)n;
    UNSUPPORTED("GetOutputDerivatives (maxOutputDerivativeOrder = 0)");
}
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_I;
    fmi3Status s = (fmi3Status)cfmu_do_step(&F->g, t, h);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = F->g.terminating ? fmi3True : fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = model_time(&F->g);
    return s;
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clock, fmi3Float64 t) {
    CHECK_I; return (fmi3Status)cfmu_activate(&F->g, clock, t);
}
