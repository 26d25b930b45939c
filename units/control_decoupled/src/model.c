/* The decoupled baseline law's side of the shared FMI glue (cfmu_glue.h).
 *
 * The control law itself is CasADi-generated C (decoupled_gen.c, from law.py);
 * this file keeps what the law does not: the variable buffer, the phase input
 * (the guidance's: post-capture from phase 2 on), the navigation's fix flag
 * (nothing commanded without a fix), input checks and the law's
 * time. The law holds no trajectory of its own: every reference comes from
 * the guidance slot. The FMI 3.0 API, its state machine, FMU state get/set and
 * serialisation are the shared glue's.
 */
#include <math.h>
#include <string.h>

#include "cfmu_glue.h"
#include "decoupled_gen.h"

static const VarInfo *find_var(unsigned vr) {
    for (int i = 0; i < N_VARS; ++i)
        if (VARS[i].vr == vr) return &VARS[i];
    return NULL;
}

/* --- the law ----------------------------------------------------------------- */

static int eval_law(model_t *s) {
    const double *arg[3] = {s->real + U_OFFSET, s->x, s->real + P_OFFSET};
    double *res[1] = {s->real + Y_OFFSET};
    long long int iw[256];
    double w[4096];
    return decoupled_law(arg, res, iw, w, 0);
}

static int check_work_sizes(void) {
    long long int n_arg, n_res, n_iw, n_w;
    decoupled_law_work(&n_arg, &n_res, &n_iw, &n_w);
    if (n_arg > 3 || n_res > 1 || n_iw > 256 || n_w > 4096) return 0;
    return 1;
}

static double norm4(const double *q) {
    return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

/* Inputs must be finite; parameters must make sense. 0 = fine. */
static int check_inputs(cfmu_t *g) {
    for (int i = 0; i < N_VARS; ++i) {
        const VarInfo *v = &VARS[i];
        if (v->offset < U_OFFSET || v->offset >= U_OFFSET + U_SIZE) continue;
        for (int k = 0; k < v->size; ++k)
            if (!isfinite(g->m.real[v->offset + k])) {
                cfmu_logf(g, CFMU_ERROR, "input %s[%d] is not finite", v->name, k + 1);
                return 1;
            }
    }
    if (g->m.phase < 0 || g->m.phase > 2) {
        cfmu_logf(g, CFMU_ERROR, "input phase = %d is not a phase (0 approach, 1 capture, 2 post-capture)",
              (int)g->m.phase);
        return 1;
    }
    return 0;
}

/* The attitude estimate and the references this law reads must be quaternions
 * (0 = fine). Before
 * the navigation and the guidance have answered they are zeros: `quiet` (at
 * initialisation) then only reports it, and the law commands nothing. */
static int check_attitudes(cfmu_t *g, int quiet) {
    static const struct { int offset; const char *name; } Q[] = {
        {OFF_q_O_C_est, "q_O_C_est"}, {OFF_q_O_C_ref, "q_O_C_ref"}, {OFF_q_O_E_ref, "q_O_E_ref"}};
    for (int i = 0; i < 3; ++i) {
        double n = norm4(g->m.real + Q[i].offset);
        if (!(n > 0.5 && n < 1.5)) {
            if (!quiet)
                cfmu_logf(g, CFMU_ERROR, "input %s is not a unit quaternion (norm %.3g)", Q[i].name, n);
            return 1;
        }
    }
    return 0;
}

static int check_parameters(cfmu_t *g) {
    const double *r = g->m.real;
    for (int i = P_OFFSET; i < P_OFFSET + P_SIZE; ++i)
        if (!isfinite(r[i])) { cfmu_logf(g, CFMU_ERROR, "a parameter is not finite"); return 1; }
    if (!(r[OFF_m_C_kg] > 0)) {
        cfmu_logf(g, CFMU_ERROR, "parameter m_C_kg = %g must be > 0", r[OFF_m_C_kg]);
        return 1;
    }
    for (int k = 0; k < 3; ++k)
        if (!(r[OFF_I_C_C + k] > 0)) {   /* the law uses the diagonal */
            cfmu_logf(g, CFMU_ERROR, "parameter I_C_C[%d] = %g must be > 0", k + 1, r[OFF_I_C_C + k]);
            return 1;
        }
    return 0;
}

/* Outputs valid at time t from the current inputs (quiet: initialisation, see
 * check_attitudes). */
static int compute_outputs(cfmu_t *g, double t, int quiet) {
    model_t *s = &g->m;
    if (check_inputs(g)) return 1;
    if (!s->tc_valid) {
        /* no target-relative fix yet: the guidance has no reference (zero
         * quaternions) and acting on the GNSS-based estimate (metres off) would
         * ask the thrusters for tens of N, as in the combined law */
        memset(s->real + Y_OFFSET, 0, Y_SIZE * sizeof(double));
        return 0;
    }
    if (check_attitudes(g, quiet)) {
        if (!quiet) return 1;
        memset(s->real + Y_OFFSET, 0, Y_SIZE * sizeof(double)); /* nothing commanded yet */
        return 0;
    }
    s->x[OFF_post_capture] = s->phase == 2 ? 1.0 : 0.0;
    if (eval_law(s) != 0) { cfmu_logf(g, CFMU_ERROR, "law evaluation failed at t = %g s", t); return 1; }
    for (int i = Y_OFFSET; i < Y_OFFSET + Y_SIZE; ++i)
        if (!isfinite(s->real[i])) { cfmu_logf(g, CFMU_ERROR, "non-finite output at t = %g s", t); return 1; }
    return 0;
}

/* --- the glue's model functions -------------------------------------------------- */

int model_defaults(cfmu_t *g) {
    if (!check_work_sizes()) {
        cfmu_logf(g, CFMU_ERROR, "internal: CasADi work arrays larger than reserved");
        return CFMU_ERROR;
    }
    memcpy(g->m.real, START, sizeof START);
    g->m.tc_valid = 1;   /* the contract's start: valid when unconnected */
    return CFMU_OK;
}

int model_initialize(cfmu_t *g, double t0) {
    g->m.time = t0;
    if (check_parameters(g)) return CFMU_ERROR;
    memset(g->m.x, 0, sizeof g->m.x);
    return compute_outputs(g, t0, 1) ? CFMU_ERROR : CFMU_OK;
}

/* before initialisation ends the outputs are their start values */
int model_init_outputs(cfmu_t *g, double t0) {
    (void)g; (void)t0;
    return CFMU_OK;
}

int model_step(cfmu_t *g, double t, double h) {
    if (!(h > 0)) {
        cfmu_logf(g, CFMU_ERROR, "communication step size %g s must be > 0", h);
        return CFMU_ERROR;
    }
    if (fabs(t - g->m.time) > 1e-9 * fmax(1.0, fabs(g->m.time))) {
        cfmu_logf(g, CFMU_ERROR, "currentCommunicationPoint %.17g s is not the FMU time %.17g s", t, g->m.time);
        return CFMU_ERROR;
    }
    if (compute_outputs(g, t + h, 0)) return CFMU_ERROR; /* recoverable: not Fatal */
    g->m.time = t + h;
    return CFMU_OK;
}

double model_time(const cfmu_t *g) { return g->m.time; }

int model_get(cfmu_t *g, unsigned vr, char kind, double *real, int *integer, size_t room, size_t *count) {
    if (kind == 'i' && vr == PHASE_VR) {
        *integer = g->m.phase;
        *count = 1;
        return CFMU_OK;
    }
    if (kind == 'b' && vr == TC_VALID_VR) {
        *integer = g->m.tc_valid;
        *count = 1;
        return CFMU_OK;
    }
    if (kind == 'r' && vr == 0) {  /* the independent variable */
        *real = g->m.time;
        *count = 1;
        return CFMU_OK;
    }
    const VarInfo *v = kind == 'r' ? find_var(vr) : NULL;
    if (!v) {
        cfmu_logf(g, CFMU_ERROR, "get: unknown value reference %u", vr);
        return CFMU_ERROR;
    }
    if ((size_t)v->size > room) {
        cfmu_logf(g, CFMU_ERROR, "get %s: nValues too small for its %d values", v->name, v->size);
        return CFMU_ERROR;
    }
    memcpy(real, g->m.real + v->offset, v->size * sizeof(double));
    *count = v->size;
    return CFMU_OK;
}

int model_set(cfmu_t *g, unsigned vr, char kind, const double *real, const int *integer, size_t room, size_t *count) {
    if (kind == 'i' && vr == PHASE_VR) {
        g->m.phase = *integer;
        *count = 1;
        return CFMU_OK;
    }
    if (kind == 'b' && vr == TC_VALID_VR) {
        g->m.tc_valid = *integer != 0;
        *count = 1;
        return CFMU_OK;
    }
    const VarInfo *v = kind == 'r' ? find_var(vr) : NULL;
    if (!v || v->offset >= Y_OFFSET) {
        cfmu_logf(g, CFMU_ERROR, "set: value reference %u is not an input or parameter", vr);
        return CFMU_ERROR;
    }
    int is_param = v->offset >= P_OFFSET && v->offset < P_OFFSET + P_SIZE;
    if (is_param && g->mode != MODE_INSTANTIATED && g->mode != MODE_INIT) {
        cfmu_logf(g, CFMU_ERROR, "parameter %s is fixed after initialisation", v->name);
        return CFMU_ERROR;
    }
    if ((size_t)v->size > room) {
        cfmu_logf(g, CFMU_ERROR, "set %s: nValues too small for its %d values", v->name, v->size);
        return CFMU_ERROR;
    }
    memcpy(g->m.real + v->offset, real, v->size * sizeof(double));
    *count = v->size;
    return CFMU_OK;
}
