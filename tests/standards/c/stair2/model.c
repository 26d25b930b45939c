/* FMI 2.0 co-simulation "stair": counter (Integer output, vr 1) steps up by one
 * every second; a doStep that would pass t_end (9 s) completes the step only to
 * t_end and ends the simulation there: Discard, fmi2Terminated = true and
 * fmi2LastSuccessfulTime = t_end (FMI 2.0 section 4.2.3: the importer should end
 * the simulation). The FMI side is the shared glue's (g->terminating). */
#include <math.h>
#include "cfmu_glue.h"

#define T_END 9.0
#define VR_COUNTER 1u

int model_defaults(cfmu_t *g) { g->m.time = 0.0; g->m.counter = 1; return CFMU_OK; }
int model_init_outputs(cfmu_t *g, double t0) { g->m.time = t0; g->m.counter = 1; return CFMU_OK; }
int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }
double model_time(const cfmu_t *g) { return g->m.time; }

int model_step(cfmu_t *g, double t, double h) {
    double end = t + h;
    if (end > T_END + 1e-9) { end = T_END; g->terminating = 1; }
    g->m.counter = 1 + (int)floor(end + 1e-9);
    g->m.time = end;
    return g->terminating ? CFMU_DISCARD : CFMU_OK;
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    (void)real;
    if (kind != 'i' || vr != VR_COUNTER || room < 1) {
        cfmu_logf(g, CFMU_ERROR, "no variable %u of this type", vr);
        return CFMU_ERROR;
    }
    integer[0] = g->m.counter;
    *count = 1;
    return CFMU_OK;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    (void)kind; (void)real; (void)integer; (void)room; (void)count;
    cfmu_logf(g, CFMU_ERROR, "variable %u cannot be set (the stair has no inputs or parameters)", vr);
    return CFMU_ERROR;
}
