/* FMI 3.0 co-simulation: an array input sized by a structural parameter.
 *
 *   n      (vr 1, UInt64 structuralParameter, start 3; settable only in
 *           configuration mode, 1..16)
 *   u[n]   (vr 2, Float64 input, start 1 2 3 ...: element k starts at k)
 *   y[n]   (vr 3, Float64 output, y = u)
 *   sum_u  (vr 4, Float64 output)
 *   label  (vr 5, String output, "n=<n>")
 *   blob   (vr 6, Binary output, the n bytes 0..n-1)
 *   time   (vr 0)
 */
#include <stdio.h>
#include "cfmu_glue.h"

enum { VR_TIME, VR_N, VR_U, VR_Y, VR_SUM, VR_LABEL, VR_BLOB };

int model_defaults(cfmu_t *g) {
    model_t *m = &g->m;
    m->time = 0.0;
    m->n = 3;
    for (int k = 0; k < N_MAX; k++) m->u[k] = k + 1;
    return CFMU_OK;
}
int model_init_outputs(cfmu_t *g, double t0) { g->m.time = t0; return CFMU_OK; }
int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }
double model_time(const cfmu_t *g) { return g->m.time; }
int model_step(cfmu_t *g, double t, double h) { g->m.time = t + h; return CFMU_OK; }

static int fail(cfmu_t *g, const char *what, unsigned vr) {
    cfmu_logf(g, CFMU_ERROR, "value reference %u: %s", vr, what);
    return CFMU_ERROR;
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    model_t *m = &g->m;
    (void)integer;
    if (kind != 'r') return fail(g, "no variable of this type", vr);
    size_t need = vr == VR_U || vr == VR_Y ? (size_t)m->n : 1;
    if (room < need) return fail(g, "fewer values given than the array's length n", vr);
    *count = need;
    switch (vr) {
    case VR_TIME: real[0] = m->time; return CFMU_OK;
    case VR_U: case VR_Y: for (size_t j = 0; j < m->n; j++) real[j] = m->u[j]; return CFMU_OK;
    case VR_SUM: {
        double sum = 0.0;
        for (size_t j = 0; j < m->n; j++) sum += m->u[j];
        real[0] = sum;
        return CFMU_OK;
    }
    }
    return fail(g, "no Float64 variable", vr);
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    model_t *m = &g->m;
    (void)integer;
    if (kind != 'r' || vr != VR_U) return fail(g, "only u is settable", vr);
    if (room < m->n) return fail(g, "fewer values given than the array's length n", vr);
    for (size_t j = 0; j < m->n; j++) m->u[j] = real[j];
    *count = m->n;
    return CFMU_OK;
}

int model_get_uint64(cfmu_t *g, unsigned vr, unsigned long long *value) {
    if (vr != VR_N) return fail(g, "no UInt64 variable", vr);
    *value = g->m.n;
    return CFMU_OK;
}

int model_set_uint64(cfmu_t *g, unsigned vr, unsigned long long value) {
    if (vr != VR_N) return fail(g, "no UInt64 variable", vr);
    if (g->mode != MODE_CONFIG) return fail(g, "n is a structural parameter: set it in configuration mode", vr);
    if (value < 1 || value > N_MAX) return fail(g, "n must be 1..16", vr);
    g->m.n = value;
    return CFMU_OK;
}

int model_get_string(cfmu_t *g, unsigned vr, const char **value) {
    if (vr != VR_LABEL) return fail(g, "no String variable", vr);
    snprintf(g->m.label, sizeof g->m.label, "n=%llu", g->m.n);
    *value = g->m.label;
    return CFMU_OK;
}

int model_set_string(cfmu_t *g, unsigned vr, const char *value) {
    (void)value;
    return fail(g, vr == VR_LABEL ? "label is an output" : "no String variable", vr);
}

int model_get_binary(cfmu_t *g, unsigned vr, const unsigned char **value, size_t *size) {
    if (vr != VR_BLOB) return fail(g, "no Binary variable", vr);
    for (size_t j = 0; j < g->m.n; j++) g->m.blob[j] = (unsigned char)j;
    *value = g->m.blob;
    *size = (size_t)g->m.n;
    return CFMU_OK;
}

int model_set_binary(cfmu_t *g, unsigned vr, const unsigned char *value, size_t size) {
    (void)value; (void)size;
    return fail(g, vr == VR_BLOB ? "blob is an output" : "no Binary variable", vr);
}
