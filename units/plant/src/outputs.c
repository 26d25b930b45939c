/* Outputs: integration frame N (inertial axes, origin on the reference orbit)
 * -> LVLH O and ECI I; diagnostics (momentum, energy, work); IMU specific force. */
#include "plant.h"

typedef struct {
    double R_O_I[9];
    double w_OI_N[3];
    const orbit_frame *of;
} to_O;

static void pose_out(const to_O *T, const double *r_N, const double *v_N, const double *R_N_X,
                     const double *w_XI_X, double *r_O, double *v_O, double *q_O_X, double *w_XO_X) {
    double wxr[3], R_O_X[9], w_OI_X[3];
    m3_mul_v(r_O, T->R_O_I, r_N);
    if (v_O) {
        m3_mul_v(v_O, T->R_O_I, v_N);
        v3_cross(wxr, T->of->w_OI_O, r_O);
        v3_sub(v_O, v_O, wxr);
    }
    m3_mul(R_O_X, T->R_O_I, R_N_X);
    quat_from_dcm(q_O_X, R_O_X);
    if (w_XO_X) {
        m3t_mul_v(w_OI_X, R_N_X, T->w_OI_N);
        v3_sub(w_XO_X, w_XI_X, w_OI_X);
    }
}

/* the target's CoM (bus and panels where they are now) in O */
static void target_com_out(const plant_t *p, const to_O *T, const mb_kin *k, double *r_O, double *v_O) {
    const int bodies[3] = {p->k.target, p->k.panel[0], p->k.panel[1]};
    double r_N[3] = {0.0, 0.0, 0.0}, v_N[3] = {0.0, 0.0, 0.0}, m = 0.0, wxr[3];
    for (int j = 0; j < 3; j++) {
        if (bodies[j] < 0) continue;
        const rbi *I = &p->mb.b[bodies[j]].I;
        double r[3], v[3];
        mb_point(k, bodies[j], I->c, r, v);
        v3_axpy(r_N, I->m, r);
        v3_axpy(v_N, I->m, v);
        m += I->m;
    }
    v3_scale(r_N, r_N, 1.0 / m);
    v3_scale(v_N, v_N, 1.0 / m);
    m3_mul_v(r_O, T->R_O_I, r_N);
    m3_mul_v(v_O, T->R_O_I, v_N);
    v3_cross(wxr, T->of->w_OI_O, r_O);
    v3_sub(v_O, v_O, wxr);
}

static double spring_energy(const plant_t *p, const double *q) {
    double V = 0.0;
    for (int i = 0; i < p->mb.nb; i++) {
        const mb_body *b = &p->mb.b[i];
        if (b->type != MB_FREE && b->k != 0.0)
            for (int c = 0; c < b->nq; c++) V += 0.5 * b->k * q[b->iq + c] * q[b->iq + c];
    }
    return V;
}

int plant_outputs(plant_t *p) {
    double *R = p->R;
    int *I = p->I;
    const mb_model *m = &p->mb;
    plant_aux aux;
    double xdot[PLANT_MAX_X];
    if (plant_derivatives(p, p->time, p->x, xdot, &aux) != 0) return -1;
    const mb_kin *k = &aux.kin;
    to_O T;
    T.of = &aux.of;
    m3_transpose(T.R_O_I, aux.of.R_I_O);
    m3_mul_v(T.w_OI_N, aux.of.R_I_O, aux.of.w_OI_O);

    const int c = p->k.bus, t = p->k.target, l7 = p->k.link[6];
    pose_out(&T, k->p_N[c], NULL, k->R_N_B[c], k->v[c], &R[R_r_C_O], NULL, &R[R_q_O_C], &R[R_w_CO_C]);
    double v_N[3];
    mb_point(k, c, (double[3]){0, 0, 0}, NULL, v_N);
    pose_out(&T, k->p_N[c], v_N, k->R_N_B[c], k->v[c], &R[R_r_C_O], &R[R_v_C_O], &R[R_q_O_C], &R[R_w_CO_C]);
    v3_copy(&R[R_w_CI_C], k->v[c]);

    mb_point(k, t, (double[3]){0, 0, 0}, NULL, v_N);
    pose_out(&T, k->p_N[t], v_N, k->R_N_B[t], k->v[t], &R[R_r_T_O], &R[R_v_T_O], &R[R_q_O_T], &R[R_w_TO_T]);
    v3_copy(&R[R_w_TI_T], k->v[t]);
    target_com_out(p, &T, k, &R[R_r_Tcom_O], &R[R_v_Tcom_O]);

    double r_N[3], e[3] = {0.0, 0.0, p->k.l_ee};
    mb_point(k, l7, e, r_N, v_N);
    pose_out(&T, r_N, v_N, k->R_N_B[l7], k->v[l7], &R[R_r_E_O], &R[R_v_E_O], &R[R_q_O_E], &R[R_w_EO_E]);

    double R_T_G[9], R_N_G[9], q_T_G[4], w_GI_G[3];
    memcpy(q_T_G, &R[R_q_T_G], sizeof q_T_G);
    quat_to_dcm(R_T_G, q_T_G);
    m3_mul(R_N_G, k->R_N_B[t], R_T_G);
    m3t_mul_v(w_GI_G, R_T_G, k->v[t]);
    mb_point(k, t, &R[R_r_G_T], r_N, v_N);
    pose_out(&T, r_N, v_N, R_N_G, w_GI_G, &R[R_r_G_O], &R[R_v_G_O], &R[R_q_O_G], &R[R_w_GO_G]);

    const double *q = p->x, *v = p->x + m->nq;
    for (int j = 0; j < 7; j++) {
        const mb_body *b = &m->b[p->k.link[j]];
        R[R_q + j] = q[b->iq];
        R[R_qd + j] = v[b->iv];
    }

    for (int t2 = 0; t2 < 2; t2++) {
        const int sb = p->k.slosh[t2];
        if (sb >= 0 && m->b[sb].type == MB_BALL) {
            /* bob position R_C_B c minus its rest point L d0 */
            double Rb[9], u[3];
            quat_to_dcm(Rb, q + m->b[sb].iq);
            m3_mul_v(u, Rb, m->b[sb].I.c);
            v3_sub(&R[R_u_slosh_C + 3 * t2], u, m->b[sb].I.c);
            R[R_f_slosh_now + t2] = sqrt(p->a_slosh[t2] / p->k.slosh_L[t2]) / (2.0 * M_PI);
        } else {
            for (int a = 0; a < 3; a++) R[R_u_slosh_C + 3 * t2 + a] = sb >= 0 ? q[m->b[sb].iq + a] : 0.0;
            R[R_f_slosh_now + t2] = sb >= 0 ? p->R[R_f_slosh + t2] : 0.0;
        }
        const int pb = p->k.panel[t2];
        R[R_theta_flex + t2] = (pb >= 0 && m->b[pb].nq == 1) ? q[m->b[pb].iq] : 0.0;
        const int wb = p->k.array[t2];
        R[R_theta_array + t2] = (wb >= 0 && m->b[wb].nq == 1) ? q[m->b[wb].iq] : 0.0;
    }

    mb_point(k, c, (double[3]){0, 0, 0}, NULL, v_N);
    v3_add(&R[R_r_C_I], aux.of.R0_I, k->p_N[c]);
    v3_add(&R[R_v_C_I], aux.of.V0_I, v_N);
    quat_from_dcm(&R[R_q_I_C], k->R_N_B[c]);
    v3_copy(&R[R_r_sun_I], p->k.env.r_sun_I);
    v3_copy(&R[R_r_moon_I], p->k.env.r_moon_I);
    plant_specific_force(p, &aux, c, &R[R_r_imu_C], &R[R_f_imu_C]);

    double pN[3], LN[3], h_N[3];
    mb_momentum(m, k, pN, LN);
    plant_drive_momentum(p, k, LN);
    m3_mul_v(h_N, k->R_N_B[c], &R[R_h_rw_C]);
    v3_add(LN, LN, h_N);
    v3_copy(&R[R_p_tot_I], pN);
    v3_copy(&R[R_L_tot_I], LN);
    m3_mul_v(&R[R_p_tot_O], T.R_O_I, pN);
    m3_mul_v(&R[R_L_tot_O], T.R_O_I, LN);
    double qj[7], qdj[7];
    for (int j = 0; j < 7; j++) { qj[j] = R[R_q + j]; qdj[j] = R[R_qd + j]; }
    R[R_E_tot] = mb_kinetic_energy(m, k) + spring_energy(p, q) + plant_drive_outputs(p, qj, qdj);
    R[R_W_joint] = p->x[m->nq + m->nv];

    double self_clr;
    const double clr = plant_clearance(p, k, NULL, &self_clr);
    R[R_clearance] = clr;
    R[R_self_clearance] = self_clr;
    I[I_contact] = clr <= R[R_contact_margin] || self_clr <= R[R_contact_margin];
    I[I_captured] = p->captured;
    I[I_capture_status] = p->status;
    return 0;
}
