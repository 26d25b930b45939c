/* Capture: when the gripper closes inside the envelope, the target is locked
 * to link 7 (stacked model). Post-capture velocities follow from conservation
 * of the generalized momentum of the stacked tree, H+ v+ = sum_i J_i^T h_i-
 * (Yoshida & Sashida 1993, paper refs [60, 61]): the impulse is internal, so
 * total linear and angular momentum are unchanged and no joint motor delivers
 * an impulse. */
#include "plant.h"

static void end_effector_and_grasp(const plant_t *p, const mb_kin *kin, double *rE, double *vE,
                                   double *rG, double *vG) {
    const double e[3] = {0.0, 0.0, p->k.l_ee};
    mb_point(kin, p->k.link[6], e, rE, vE);
    mb_point(kin, p->k.target, &p->R[R_r_G_T], rG, vG);
}

static int lock_target(plant_t *p, const mb_kin *pre) {
    const mb_model old = p->mb;
    const int nb = old.nb, t = p->k.target, l7 = p->k.link[6];
    /* body momenta about their origins, in body coordinates: unchanged by the
     * rebuild because every body keeps its frame */
    double h[MB_MAXB][6];
    for (int i = 0; i < nb; i++) rbi_mul(h[i], &old.b[i].I, pre->v[i]);
    double R_7_N[9], d[3];
    m3_transpose(R_7_N, pre->R_N_B[l7]);
    m3_mul(p->R_7_T, R_7_N, pre->R_N_B[t]);
    v3_sub(d, pre->p_N[t], pre->p_N[l7]);
    m3_mul_v(p->r_T_7, R_7_N, d);
    double x_old[PLANT_MAX_X];
    memcpy(x_old, p->x, sizeof x_old);
    p->captured = 1;
    if (plant_build_tree(p, 1) != 0) return -1;
    const mb_model *m = &p->mb;
    double *q = p->x, *v = p->x + m->nq;
    for (int i = 0; i < nb; i++)
        for (int j = 0; j < m->b[i].nq; j++) q[m->b[i].iq + j] = x_old[old.b[i].iq + j];
    mb_kin kin;
    double zero[MB_MAXV] = {0};
    mb_kinematics(m, q, zero, &kin);
    double H[MB_MAXV * MB_MAXV], pgen[MB_MAXV];
    mb_crba(m, &kin, H);
    mb_generalized_momentum(m, &kin, (const double (*)[6])h, pgen);
    if (chol_factor(H, m->nv) != 0) {
        plant_error(p, "stacked mass matrix not positive definite at capture");
        return -1;
    }
    chol_solve(H, m->nv, pgen);
    memcpy(v, pgen, sizeof(double) * (size_t)m->nv);
    /* W_joint, the reference orbit and the drives (rotors keep their motion:
     * the gear springs take up the link's jump) carry over */
    memcpy(p->x + m->nq + m->nv, x_old + old.nq + old.nv, sizeof(double) * (size_t)(1 + ENV_NX + plant_drive_nx(p)));
    return 0;
}

int plant_try_capture(plant_t *p) {
    if (p->captured) return 0;
    if (!p->I[I_grip]) { p->status = CAPTURE_OPEN; return 0; }
    mb_kin kin;
    mb_kinematics(&p->mb, p->x, p->x + p->mb.nq, &kin);
    double rE[3], vE[3], rG[3], vG[3], dr[3], dv[3];
    end_effector_and_grasp(p, &kin, rE, vE, rG, vG);
    v3_sub(dr, rE, rG);
    v3_sub(dv, vE, vG);
    if (v3_norm(dr) > p->R[R_cap_pos_tol]) { p->status = CAPTURE_REFUSED_DISTANCE; return 0; }
    if (v3_norm(dv) > p->R[R_cap_vel_tol]) { p->status = CAPTURE_REFUSED_VELOCITY; return 0; }
    if (lock_target(p, &kin) != 0) return -1;
    p->status = CAPTURE_DONE;
    return 0;
}
