/* The plant's side of the shared FMI glue (cfmu_glue.h): initialisation,
 * stepping with its log lines, value access through access.c. */
#include <math.h>
#include "access.h"
#include "cfmu_glue.h"

static int fail(cfmu_t *g, const char *what) {
    cfmu_logf(g, CFMU_ERROR, "%s: %s", what, g->m.msg);
    g->failed = 1;
    return CFMU_ERROR;
}

int model_defaults(cfmu_t *g) {
    plant_defaults(&g->m);
    return CFMU_OK;
}

int model_initialize(cfmu_t *g, double t0) {
    if (plant_initialize(&g->m, t0) != 0) return fail(g, "initialisation failed");
    cfmu_logf(g, CFMU_OK, "initialised: %d bodies, %d coordinates, %d velocities",
              g->m.mb.nb, g->m.mb.nq, g->m.mb.nv);
    return CFMU_OK;
}

int model_init_outputs(cfmu_t *g, double t0) {
    /* evaluate the initial state now but keep the parameters settable */
    int rc = plant_initialize(&g->m, t0);
    g->m.ready = 0;
    if (rc != 0) {
        cfmu_logf(g, CFMU_ERROR, "initial outputs: %s", g->m.msg);
        return CFMU_ERROR;
    }
    return CFMU_OK;
}

int model_step(cfmu_t *g, double t, double h) {
    plant_t *p = &g->m;
    if (fabs(t - p->time) > 1e-9 * fmax(1.0, fabs(t)))
        cfmu_logf(g, CFMU_WARNING, "DoStep at t = %.12g s but the FMU is at %.12g s; continuing from t", t, p->time);
    p->time = t;
    const int was = p->status;
    if (plant_step(p, h) != 0) return fail(g, "step failed");
    if (p->status != was && p->status != CAPTURE_OPEN) {
        static const char *text[] = {"open", "captured", "refused: end-effector too far from the grasping point",
                                     "refused: relative velocity too high"};
        cfmu_logf(g, CFMU_OK, "capture at t = %.6g s: %s", t, text[p->status]);
    }
    return CFMU_OK;
}

double model_time(const cfmu_t *g) { return g->m.time; }

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    (void)room;  /* scalars only: room >= 1 here */
    int rc = access_get(&g->m, vr, kind, real, integer);
    if (rc != ACCESS_OK) {
        cfmu_logf(g, CFMU_ERROR, "get value reference %u: %s", vr, access_error_text(rc));
        return CFMU_ERROR;
    }
    *count = 1;
    return CFMU_OK;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    (void)room;
    int rc = access_set(&g->m, vr, kind, real ? *real : 0.0, integer ? *integer : 0);
    if (rc != ACCESS_OK) {
        cfmu_logf(g, CFMU_ERROR, "set value reference %u: %s", vr, access_error_text(rc));
        return CFMU_ERROR;
    }
    *count = 1;
    return CFMU_OK;
}
