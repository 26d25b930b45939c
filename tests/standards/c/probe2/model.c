/* FMI 2.0 co-simulation "probe" for the SSP tests: discrete sources and echoes.
 *
 * Outputs after each doStep: count (Integer, steps taken), odd (Boolean,
 * count is odd), phase (Enumeration Mode: 1 + count % 3, items Off=1 On=2
 * Boost=3); echoes of the inputs r_in (Real), i_in (Integer), b_in (Boolean),
 * e_in (Enumeration); and the parameters r_par, i_par, flag, mode_par as
 * outputs, so a test can see what the importer set.
 *
 * Real vr: r_in 0, echo_r 1, r_par 2, r_par_out 3
 * Integer vr (Enumerations share this space): count 0, i_in 1, echo_i 2,
 *   i_par 3, i_par_out 4, phase 5, e_in 6, echo_e 7, mode_par 8, mode_par_out 9
 * Boolean vr: odd 0, b_in 1, echo_b 2, flag 3, flag_out 4
 *
 * The FMI side is the shared glue's; outputs are recomputed on every get, so an
 * echo follows its input at once (direct feedthrough). */
#include <string.h>
#include "cfmu_glue.h"

static void outputs(model_t *p) {
    p->r[1] = p->r[0]; p->r[3] = p->r[2];
    p->i[2] = p->i[1]; p->i[4] = p->i[3]; p->i[5] = 1 + p->i[0] % 3; p->i[7] = p->i[6];
    p->i[9] = p->i[8];
    p->b[0] = p->i[0] % 2 == 1; p->b[2] = p->b[1]; p->b[4] = p->b[3];
}

int model_defaults(cfmu_t *g) {
    model_t *p = &g->m;
    memset(p, 0, sizeof *p);
    p->r[2] = 1.5; p->i[3] = 3; p->i[6] = 1; p->i[8] = 1;
    outputs(p);
    return CFMU_OK;
}
int model_init_outputs(cfmu_t *g, double t0) { g->m.time = t0; outputs(&g->m); return CFMU_OK; }
int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }
double model_time(const cfmu_t *g) { return g->m.time; }

int model_step(cfmu_t *g, double t, double h) {
    g->m.i[0] += 1;
    g->m.time = t + h;
    outputs(&g->m);
    return CFMU_OK;
}

/* the one value of (kind, vr), or NULL (logged) */
static void *slot(cfmu_t *g, unsigned vr, char kind, size_t room) {
    size_t n = kind == 'r' ? N_REAL : kind == 'i' ? N_INTEGER : kind == 'b' ? N_BOOLEAN : 0;
    if (vr >= n || room < 1) {
        cfmu_logf(g, CFMU_ERROR, "no variable %u of this type", vr);
        return NULL;
    }
    return kind == 'r' ? (void *)&g->m.r[vr] : kind == 'i' ? (void *)&g->m.i[vr] : (void *)&g->m.b[vr];
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    outputs(&g->m);
    void *v = slot(g, vr, kind, room);
    if (!v) return CFMU_ERROR;
    if (kind == 'r') real[0] = *(double *)v; else integer[0] = *(int *)v;
    *count = 1;
    return CFMU_OK;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    void *v = slot(g, vr, kind, room);
    if (!v) return CFMU_ERROR;
    if (kind == 'r') *(double *)v = real[0]; else *(int *)v = integer[0];
    *count = 1;
    return CFMU_OK;
}
