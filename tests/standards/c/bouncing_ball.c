/* BouncingBall, model exchange, FMI 2.0 (default) or 3.0 (-DFMI3): a state
 * event, a time event and an event iteration in one small model.
 *
 *   der(h) = v,  der(v) = -g        (while in flight)
 *   event indicator z = h: when h reaches 0 moving down, v := -e v; below v_min
 *   the ball stays on the ground (v = 0, der(v) = 0).
 *   time event at t_kick (>= 0): a two-pass event iteration -- the first
 *   newDiscreteStates arms the kick and asks for another pass, the second adds
 *   dv_kick to v and lifts the ball off the ground.
 *
 * Variables (value references): h 1 [m], der(h) 2, v 3 [m/s], der(v) 4, g 5
 * [m/s2], e 6, v_min 7 [m/s], t_kick 8 [s], dv_kick 9 [m/s], bounces 10
 * (integer), kicks 11 (integer). */
#include <float.h>
#include <stdlib.h>
#include <string.h>
#ifdef FMI3
#include "fmi3Functions.h"
#else
#include "fmi2Functions.h"
#endif

typedef struct {
    double time, h, v, g, e, v_min, t_kick, dv_kick;
    int bounces, kicks, on_ground, kick_armed;
    void *env;
    void *log;
} Ball;

static void defaults(Ball *b) {
    b->time = 0; b->h = 1; b->v = 0; b->g = 9.81; b->e = 0.7; b->v_min = 0.1;
    b->t_kick = -1; b->dv_kick = 0; b->bounces = b->kicks = b->on_ground = b->kick_armed = 0;
}

static double der_v(const Ball *b) { return b->on_ground ? 0.0 : -b->g; }

static int get_real(Ball *b, unsigned vr, double *out) {
    switch (vr) {
    case 1: *out = b->h; return 0;
    case 2: *out = b->v; return 0;
    case 3: *out = b->v; return 0;
    case 4: *out = der_v(b); return 0;
    case 5: *out = b->g; return 0;
    case 6: *out = b->e; return 0;
    case 7: *out = b->v_min; return 0;
    case 8: *out = b->t_kick; return 0;
    case 9: *out = b->dv_kick; return 0;
    }
    return -1;
}

static int set_real(Ball *b, unsigned vr, double x) {
    switch (vr) {
    case 1: b->h = x; return 0;
    case 3: b->v = x; return 0;
    case 5: b->g = x; return 0;
    case 6: b->e = x; return 0;
    case 8: b->t_kick = x; return 0;
    case 9: b->dv_kick = x; return 0;
    }
    return -1;
}

static int get_int(Ball *b, unsigned vr, int *out) {
    if (vr == 10) { *out = b->bounces; return 0; }
    if (vr == 11) { *out = b->kicks; return 0; }
    return -1;
}

static int kick_pending(const Ball *b) { return b->t_kick >= 0 && b->kicks == 0; }

/* one pass of the event iteration; returns whether another pass is needed */
static int update(Ball *b, int *states_changed) {
    *states_changed = 0;
    if (kick_pending(b) && b->time >= b->t_kick) {
        if (!b->kick_armed) { b->kick_armed = 1; return 1; }
        b->v += b->dv_kick; b->on_ground = 0; b->kicks++; b->kick_armed = 0;
        *states_changed = 1;
    }
    if (!b->on_ground && b->h <= 0 && b->v < 0) {
        b->h = DBL_MIN;  /* back above the indicator's zero, so the next fall is an event again */
        b->v = -b->e * b->v;
        b->bounces++;
#ifndef ZENO  /* -DZENO: never at rest, so the bounces pile up (the event indicator chatters) */
        if (b->v < b->v_min) { b->v = 0; b->on_ground = 1; }
#endif
        *states_changed = 1;
    }
    return 0;
}

#ifndef FMI3
/* ---------------------------------------------------------------- FMI 2.0 */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat; return fmi2OK;
}
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log) {
    (void)name; (void)res; (void)cb; (void)vis; (void)log;
    if (type != fmi2ModelExchange || !guid || strcmp(guid, MODEL_GUID) != 0) return NULL;
    Ball *b = calloc(1, sizeof(Ball));
    if (b) defaults(b);
    return b;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) {
    (void)td; (void)tol; (void)sd; (void)t1; ((Ball *)c)->time = t0; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { defaults(c); return fmi2OK; }
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) if (get_real(c, vr[k], &v[k])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    for (size_t k = 0; k < n; k++) if (set_real(c, vr[k], v[k])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t k = 0; k < n; k++) if (get_int(c, vr[k], &v[k])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Ball *b = c;
    int changed;
    info->newDiscreteStatesNeeded = update(b, &changed);
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed;
    info->nextEventTimeDefined = kick_pending(b);
    info->nextEventTime = kick_pending(b) ? b->t_kick : 0;
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean ns, fmi2Boolean *ev, fmi2Boolean *term) {
    (void)c; (void)ns; *ev = fmi2False; *term = fmi2False; return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Ball *)c)->time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) {
    Ball *b = c; if (n != 2) return fmi2Error; b->h = x[0]; b->v = x[1]; return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    Ball *b = c; if (n != 2) return fmi2Error; x[0] = b->h; x[1] = b->v; return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n) {
    Ball *b = c; if (n != 2) return fmi2Error; dx[0] = b->v; dx[1] = der_v(b); return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) {
    Ball *b = c; if (n != 1) return fmi2Error; z[0] = b->on_ground ? 1.0 : b->h; return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) {
    (void)c; for (size_t k = 0; k < n; k++) x[k] = 1.0; return fmi2OK;
}
#else
/* ---------------------------------------------------------------- FMI 3.0 */
const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String c[]) {
    (void)i; (void)on; (void)n; (void)c; return fmi3OK;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
        fmi3Boolean vis, fmi3Boolean log, fmi3InstanceEnvironment env, fmi3LogMessageCallback cb) {
    (void)name; (void)res; (void)vis; (void)log; (void)env; (void)cb;
    if (!token || strcmp(token, MODEL_GUID) != 0) return NULL;
    Ball *b = calloc(1, sizeof(Ball));
    if (b) defaults(b);
    return b;
}
void fmi3FreeInstance(fmi3Instance i) { free(i); }
fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean td, fmi3Float64 tol, fmi3Float64 t0,
                                       fmi3Boolean sd, fmi3Float64 t1) {
    (void)td; (void)tol; (void)sd; (void)t1; ((Ball *)i)->time = t0; return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance i) { (void)i; return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance i) { (void)i; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance i) { (void)i; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance i) { defaults(i); return fmi3OK; }
fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] == 0) { v[k] = ((Ball *)i)->time; continue; }
        if (get_real(i, vr[k], &v[k])) return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) if (set_real(i, vr[k], v[k])) return fmi3Error;
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    if (nv != n) return fmi3Error;
    for (size_t k = 0; k < n; k++) { int x; if (get_int(i, vr[k], &x)) return fmi3Error; v[k] = x; }
    return fmi3OK;
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance i, fmi3Boolean *need, fmi3Boolean *term, fmi3Boolean *nom,
        fmi3Boolean *val, fmi3Boolean *defined, fmi3Float64 *next) {
    Ball *b = i;
    int changed;
    *need = update(b, &changed);
    *term = fmi3False; *nom = fmi3False; *val = changed;
    *defined = kick_pending(b);
    *next = kick_pending(b) ? b->t_kick : 0;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance i) { (void)i; return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance i, fmi3Boolean ns, fmi3Boolean *ev, fmi3Boolean *term) {
    (void)i; (void)ns; *ev = fmi3False; *term = fmi3False; return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance i, fmi3Float64 t) { ((Ball *)i)->time = t; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance i, const fmi3Float64 x[], size_t n) {
    Ball *b = i; if (n != 2) return fmi3Error; b->h = x[0]; b->v = x[1]; return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance i, fmi3Float64 x[], size_t n) {
    Ball *b = i; if (n != 2) return fmi3Error; x[0] = b->h; x[1] = b->v; return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance i, fmi3Float64 dx[], size_t n) {
    Ball *b = i; if (n != 2) return fmi3Error; dx[0] = b->v; dx[1] = der_v(b); return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance i, fmi3Float64 z[], size_t n) {
    Ball *b = i; if (n != 1) return fmi3Error; z[0] = b->on_ground ? 1.0 : b->h; return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance i, fmi3Float64 x[], size_t n) {
    (void)i; for (size_t k = 0; k < n; k++) x[k] = 1.0; return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance i, size_t *n) { (void)i; *n = 1; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance i, size_t *n) { (void)i; *n = 2; return fmi3OK; }
#endif
