/* FMI 3.0 Scheduled Execution only: an input clock `tick` (vr 1, constant
 * interval 0.1 s) whose model partition counts its activations into the
 * clocked output `count` (vr 2, Int32); `time` (vr 0) is the last activation's.
 * The master refuses it at load and the checker reports it as not supported by
 * this master; an importer of scheduled execution (FMPy) runs it. */
#include "cfmu_glue.h"

#define VR_TIME 0u
#define VR_TICK 1u
#define VR_COUNT 2u

int model_defaults(cfmu_t *g) { g->m.time = 0.0; g->m.count = 0; return CFMU_OK; }
int model_init_outputs(cfmu_t *g, double t0) { g->m.time = t0; return CFMU_OK; }
int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }
double model_time(const cfmu_t *g) { return g->m.time; }

int model_activate(cfmu_t *g, unsigned clock, double t) {
    if (clock != VR_TICK) {
        cfmu_logf(g, CFMU_ERROR, "ActivateModelPartition: %u is not an input clock (tick is %u)", clock, VR_TICK);
        return CFMU_ERROR;
    }
    if (t < g->m.time) {
        cfmu_logf(g, CFMU_ERROR, "tick activated at t = %g s, before the last activation (%g s)", t, g->m.time);
        return CFMU_ERROR;
    }
    g->m.time = t;
    g->m.count += 1;
    return CFMU_OK;
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    (void)room;
    *count = 1;
    if (kind == 'r' && vr == VR_TIME) { real[0] = g->m.time; return CFMU_OK; }
    if (kind == 'i' && vr == VR_COUNT) { integer[0] = g->m.count; return CFMU_OK; }
    cfmu_logf(g, CFMU_ERROR, "get: no variable %u of this type", vr);
    return CFMU_ERROR;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    (void)kind; (void)real; (void)integer; (void)room; (void)count;
    cfmu_logf(g, CFMU_ERROR, "set: variable %u cannot be set (Clocks has no inputs but its clock)", vr);
    return CFMU_ERROR;
}
