/* BouncingBall, model exchange (FMI 2.0 and 3.0 from the same source, through
 * the shared glue): a state event, a time event and an event iteration in one
 * small model.
 *
 *   der(h) = v,  der(v) = -g        (while in flight)
 *   event indicator z = h: when h reaches 0 moving down, v := -e v; below v_min
 *   the ball stays on the ground (v = 0, der(v) = 0).
 *   time event at t_kick (>= 0): a two-pass event iteration -- the first pass
 *   arms the kick and asks for another pass, the second adds dv_kick to v and
 *   lifts the ball off the ground.
 *
 * Variables (value references): time 0 (FMI 3.0), h 1 [m], der(h) 2, v 3 [m/s],
 * der(v) 4, g 5 [m/s2], e 6, v_min 7 [m/s], t_kick 8 [s], dv_kick 9 [m/s],
 * bounces 10 (integer), kicks 11 (integer). */
#include <float.h>
#include "cfmu_glue.h"

int model_defaults(cfmu_t *g) {
    model_t *b = &g->m;
    b->time = 0; b->h = 1; b->v = 0; b->g = 9.81; b->e = 0.7; b->v_min = 0.1;
    b->t_kick = -1; b->dv_kick = 0; b->bounces = b->kicks = b->on_ground = b->kick_armed = 0;
    return CFMU_OK;
}
int model_init_outputs(cfmu_t *g, double t0) { g->m.time = t0; return CFMU_OK; }
int model_initialize(cfmu_t *g, double t0) { return model_init_outputs(g, t0); }
double model_time(const cfmu_t *g) { return g->m.time; }
void model_set_time(cfmu_t *g, double t) { g->m.time = t; }

static double der_v(const model_t *b) { return b->on_ground ? 0.0 : -b->g; }

int model_get_states(cfmu_t *g, double *x) { x[0] = g->m.h; x[1] = g->m.v; return CFMU_OK; }
int model_set_states(cfmu_t *g, const double *x) { g->m.h = x[0]; g->m.v = x[1]; return CFMU_OK; }
int model_derivatives(cfmu_t *g, double *dx) { dx[0] = g->m.v; dx[1] = der_v(&g->m); return CFMU_OK; }
int model_event_indicators(cfmu_t *g, double *z) { z[0] = g->m.on_ground ? 1.0 : g->m.h; return CFMU_OK; }

static int kick_pending(const model_t *b) { return b->t_kick >= 0 && b->kicks == 0; }

int model_event_update(cfmu_t *g, cfmu_event_info *info) {
    model_t *b = &g->m;
    if (kick_pending(b) && b->time >= b->t_kick) {
        if (!b->kick_armed) {
            b->kick_armed = 1;
            info->needed = 1;
        } else {
            b->v += b->dv_kick; b->on_ground = 0; b->kicks++; b->kick_armed = 0;
            info->values_changed = 1;
        }
    }
    if (!info->needed && !b->on_ground && b->h <= 0 && b->v < 0) {
        b->h = DBL_MIN;  /* back above the indicator's zero, so the next fall is an event again */
        b->v = -b->e * b->v;
        b->bounces++;
#ifndef ZENO  /* -DZENO: never at rest, so the bounces pile up (the event indicator chatters) */
        if (b->v < b->v_min) { b->v = 0; b->on_ground = 1; }
#endif
        info->values_changed = 1;
    }
    info->next_time_defined = kick_pending(b);
    info->next_time = kick_pending(b) ? b->t_kick : 0.0;
    return CFMU_OK;
}

/* the Real (Float64) variables by value reference; NULL: none */
static double *real_slot(model_t *b, unsigned vr) {
    switch (vr) {
    case 0: return &b->time;
    case 1: return &b->h;
    case 3: return &b->v;
    case 5: return &b->g;
    case 6: return &b->e;
    case 7: return &b->v_min;
    case 8: return &b->t_kick;
    case 9: return &b->dv_kick;
    }
    return NULL;
}

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    model_t *b = &g->m;
    (void)room;
    *count = 1;
    if (kind == 'r') {
        if (vr == 2) { real[0] = b->v; return CFMU_OK; }         /* der(h) */
        if (vr == 4) { real[0] = der_v(b); return CFMU_OK; }     /* der(v) */
        double *x = real_slot(b, vr);
        if (x) { real[0] = *x; return CFMU_OK; }
    } else if (kind == 'i' && (vr == 10 || vr == 11)) {
        integer[0] = vr == 10 ? b->bounces : b->kicks;
        return CFMU_OK;
    }
    cfmu_logf(g, CFMU_ERROR, "get: no variable %u of this type", vr);
    return CFMU_ERROR;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    (void)integer; (void)room;
    double *x = kind == 'r' && vr != 0 && vr != 7 ? real_slot(&g->m, vr) : NULL;  /* time and the constant v_min: not settable */
    if (!x) {
        cfmu_logf(g, CFMU_ERROR, "set: variable %u cannot be set", vr);
        return CFMU_ERROR;
    }
    *x = real[0];
    *count = 1;
    return CFMU_OK;
}
