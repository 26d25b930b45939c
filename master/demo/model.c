/* Two tiny models for the master's demo, tests and benchmark, on the shared
 * FMI glue (cfmu_glue.h; FMI 2.0 and 3.0, co-simulation and model exchange).
 *
 *   decay: dx/dt = -k (x - u),  y = x            (state, no feedthrough)
 *   gain:  y = k u                               (direct feedthrough)
 *
 * Both also output their own time `t_local`, and can be told to misbehave for
 * the master's error tests: return Error from doStep once t >= fail_at (Fatal
 * once t >= fatal_at), return NaN on y once t >= nan_at, or crash (segfault)
 * once t >= crash_at. Negative values disable these. Only Real variables exist.
 */
#include <math.h>
#include "cfmu_glue.h"

static void outputs(model_t *m) {
#if DEMO_GAIN
    m->r[VR_Y] = m->r[VR_K] * m->r[VR_U];
#else
    m->r[VR_Y] = m->r[VR_X];
#endif
    m->r[VR_T] = m->time;
    m->r[VR_DER_X] = -m->r[VR_K] * (m->r[VR_X] - m->r[VR_U]);
    if (m->r[VR_NAN_AT] >= 0 && m->time >= m->r[VR_NAN_AT]) m->r[VR_Y] = NAN;
}

int model_defaults(cfmu_t *g) {
    model_t *m = &g->m;
    for (int i = 0; i < N_REALS; i++) m->r[i] = 0.0;
    m->r[VR_K] = 1.0;
    m->r[VR_X0] = 1.0;
    m->r[VR_FAIL_AT] = -1.0;
    m->r[VR_NAN_AT] = -1.0;
    m->r[VR_CRASH_AT] = -1.0;
    m->r[VR_FATAL_AT] = -1.0;
    m->time = 0.0;
    return CFMU_OK;
}

int model_init_outputs(cfmu_t *g, double t0) {
    g->m.time = t0;
    g->m.r[VR_X] = g->m.r[VR_X0];
    outputs(&g->m);
    return CFMU_OK;
}

int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }

/* exact solution over h with u held: the co-simulation step */
int model_step(cfmu_t *g, double t, double h) {
    model_t *m = &g->m;
    if (m->r[VR_FAIL_AT] >= 0 && t >= m->r[VR_FAIL_AT]) {
        cfmu_logf(g, CFMU_ERROR, "fail_at reached: failing on purpose");
        return CFMU_ERROR;
    }
    if (m->r[VR_FATAL_AT] >= 0 && t >= m->r[VR_FATAL_AT]) {
        cfmu_logf(g, CFMU_FATAL, "fatal_at reached: fatal on purpose");
        g->failed = 1;
        return CFMU_FATAL;
    }
    if (m->r[VR_CRASH_AT] >= 0 && t >= m->r[VR_CRASH_AT]) { volatile int *p = NULL; *p = 42; }
    m->time = t;
#if !DEMO_GAIN
    double k = m->r[VR_K], u = m->r[VR_U];
    m->r[VR_X] = u + (m->r[VR_X] - u) * exp(-k * h);
#endif
    m->time += h;
    outputs(m);
    return CFMU_OK;
}

double model_time(const cfmu_t *g) { return g->m.time; }

static int real_vr(cfmu_t *g, unsigned vr, char kind) {
    if (kind != 'r') {
        cfmu_logf(g, CFMU_ERROR, "no variables of this type");
        return 0;
    }
    if (vr >= N_REALS) {
        cfmu_logf(g, CFMU_ERROR, "unknown value reference %u", vr);
        return 0;
    }
    return 1;
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    (void)integer; (void)room;
    if (!real_vr(g, vr, kind)) return CFMU_ERROR;
    outputs(&g->m);   /* the gain's y follows u at once (direct feedthrough) */
    *real = g->m.r[vr];
    *count = 1;
    return CFMU_OK;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    (void)integer; (void)room;
    if (!real_vr(g, vr, kind)) return CFMU_ERROR;
    g->m.r[vr] = *real;
    *count = 1;
    return CFMU_OK;
}

int model_get_states(cfmu_t *g, double *x) { x[0] = g->m.r[VR_X]; return CFMU_OK; }
int model_set_states(cfmu_t *g, const double *x) { g->m.r[VR_X] = x[0]; return CFMU_OK; }
int model_derivatives(cfmu_t *g, double *dx) {
    outputs(&g->m);
    dx[0] = g->m.r[VR_DER_X];
    return CFMU_OK;
}
void model_set_time(cfmu_t *g, double t) { g->m.time = t; }
