/* Plant life cycle: defaults, initialisation (validate, derive constants,
 * build, initial state, outputs) and one communication step. */
#include "plant.h"

void plant_defaults(plant_t *p) {
    memset(p, 0, sizeof *p);
    plant_set_defaults(p->R, p->I);
}

static void derive_constants(plant_t *p) {
    const double *R = p->R;
    env_params *e = &p->k.env;
    e->mu = R[R_mu_E]; e->R_E = R[R_R_E]; e->J2 = R[R_J2_E];
    e->radius = R[R_R_E] + R[R_orbit_alt];
    e->inc = R[R_orbit_inc]; e->raan = R[R_orbit_raan]; e->u0 = R[R_orbit_u0];
    e->n = sqrt(e->mu / (e->radius * e->radius * e->radius));
    e->gravity = p->I[I_gravity]; e->j2 = p->I[I_j2]; e->gg = p->I[I_gravity_gradient];
    e->srp = p->I[I_srp]; e->drag = p->I[I_drag]; e->third_body = p->I[I_third_body];
    e->epoch_jd = R[R_epoch_jd]; e->mu_sun = R[R_mu_sun]; e->mu_moon = R[R_mu_moon];
    e->sun_ephemeris = p->I[I_sun_ephemeris];
    v3_copy(e->sun_dir_I, &R[R_sun_dir_I]);
    e->P_srp = R[R_P_srp]; e->C_r = R[R_C_r];
    e->rho_ref = R[R_rho_ref]; e->h_ref = R[R_h_ref]; e->H_scale = R[R_H_scale];
    e->C_d = R[R_C_d]; e->w_E = R[R_w_E];
    /* the thrusters report their wrench about the nominal CoM: F_C acts there,
     * and the true CoM (r_Ccom_C, in the bus inertia) sees the difference */
    v3_copy(p->k.r_Fcom_C, &R[R_r_Cnom_C]);
    for (int k = 0; k < 2; k++) {
        const double w = 2.0 * M_PI * R[R_f_slosh + k];
        p->k.slosh_L[k] = w > 0.0 ? G0_SLOSH / (w * w) : 0.0;
    }
    for (int i = 0; i < 4; i++) p->k.q_O_T_ref[i] = R[R_q_O_T0 + i];
    /* hold gains on the total target inertia diagonal (bus + panels at rest) */
    double Ib[9];
    inertia3_from6(Ib, &R[R_I_Tbus_T]);
    const double wn = R[R_hold_wn], z = R[R_hold_zeta];
    const double mp = R[R_m_panel], d = R[R_l_beam] + 0.5 * R[R_panel_dim + 1] + 0.5 * R[R_bus_dim_T + 1];
    const double extra[3] = {2.0 * mp * d * d, 0.0, 2.0 * mp * d * d};
    for (int i = 0; i < 3; i++) {
        const double Ii = Ib[4 * i] + extra[i];
        p->k.hold_kp[i] = Ii * wn * wn;
        p->k.hold_kd[i] = 2.0 * z * wn * Ii;
    }
}

int plant_initialize(plant_t *p, double t0) {
    p->msg[0] = 0;
    p->time = t0;
    p->captured = 0;
    p->status = CAPTURE_OPEN;
    if (plant_validate(p) != 0) return -1;
    derive_constants(p);
    if (plant_build_tree(p, 0) != 0) return -1;
    env_ephemeris(&p->k.env, t0);
    plant_initial_state(p);
    double w_gear;
    if (plant_drive_check(p, &w_gear) != 0) return -1;
    p->a_slosh[0] = p->a_slosh[1] = 0.0;
    if (plant_slosh_update(p) != 0) return -1;
    if (plant_outputs(p) != 0) return -1;
    p->ready = 1;
    return 0;
}

int plant_step(plant_t *p, double h) {
    if (!p->ready) {
        plant_error(p, "step before initialisation");
        return -1;
    }
    if (!(h > 0.0) || !isfinite(h)) {
        plant_error(p, "communication step size must be > 0 (got %g s)", h);
        return -1;
    }
    for (int i = R_INPUTS_BEGIN; i < R_INPUTS_END; i++)
        if (!isfinite(p->R[i])) {
            plant_error(p, "input value (index %d) is not finite at t = %g s", i, p->time);
            return -1;
        }
    if (plant_try_capture(p) != 0) return -1;
    /* Sun and Moon held over the step (they move 1e-8 of their distance in 10 ms) */
    env_ephemeris(&p->k.env, p->time);
    if (plant_slosh_update(p) != 0) return -1;
    const double t_end = p->time + h;
    if (plant_integrate(p, h) != 0) return -1;
    p->time = t_end;
    return plant_outputs(p);
}
