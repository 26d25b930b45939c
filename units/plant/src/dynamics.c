/* State derivative: external wrenches (environment, actuators, target AOCS),
 * joint forces (motors, slosh and flex springs), articulated-body forward
 * dynamics, and the joint-work integrand. */
#include "plant.h"

/* world force F_N at world point r_N plus world torque tau_N -> body wrench about its origin */
static void add_world_wrench(const mb_kin *kin, int i, const double *F_N, const double *r_N,
                             const double *tau_N, double *f_B) {
    double F_B[3], rel[3], r_B[3], t_B[3], m_B[3];
    m3t_mul_v(F_B, kin->R_N_B[i], F_N);
    v3_sub(rel, r_N, kin->p_N[i]);
    m3t_mul_v(r_B, kin->R_N_B[i], rel);
    v3_cross(m_B, r_B, F_B);
    v3_add(f_B, f_B, m_B);
    if (tau_N) {
        m3t_mul_v(t_B, kin->R_N_B[i], tau_N);
        v3_add(f_B, f_B, t_B);
    }
    v3_add(f_B + 3, f_B + 3, F_B);
}

/* projected-area box of body i for SRP/drag: its contact shape */
static void body_box(const plant_t *p, int i, double *dims, double *centre_B) {
    const double *R = p->R;
    v3_set(centre_B, 0, 0, 0);
    v3_set(dims, 0, 0, 0);
    if (i == p->k.bus) { v3_copy(dims, &R[R_bus_dim_C]); return; }
    if (i == p->k.target) { v3_copy(dims, &R[R_bus_dim_T]); return; }
    for (int s = 0; s < 2; s++) {
        if (i == p->k.panel[s]) {
            v3_copy(dims, &R[R_panel_dim]);
            v3_copy(centre_B, p->mb.b[i].I.c);
            return;
        }
        if (i == p->k.array[s]) {
            v3_copy(dims, &R[R_array_dim_C]);
            v3_copy(centre_B, p->mb.b[i].I.c);
            return;
        }
    }
    for (int j = 0; j < 7; j++)
        if (i == p->k.link[j]) {
            const double d = 2.0 * R[R_r_link];
            v3_copy(centre_B, p->mb.b[i].I.c);
            v3_set(dims, d, d, 2.0 * p->mb.b[i].I.c[2]);
            return;
        }
}

static void environment_wrenches(const plant_t *p, const mb_kin *kin, const orbit_frame *of, double (*f)[6]) {
    const env_params *e = &p->k.env;
    for (int i = 0; i < p->mb.nb; i++) {
        const rbi *I = &p->mb.b[i].I;
        if (I->m <= 0.0) continue;
        double r_com[3], v_com[3], g[3], F[3], tau_B[3];
        mb_point(kin, i, I->c, r_com, v_com);
        env_gravity_N(e, of, r_com, g);
        v3_scale(F, g, I->m);
        add_world_wrench(kin, i, F, r_com, NULL, f[i]);
        env_gg_torque(e, of, r_com, kin->R_N_B[i], I->Ic, tau_B);
        v3_add(f[i], f[i], tau_B);
        if (e->srp || e->drag) {
            double dims[3], c_B[3], r_c[3], v_c[3], Fs[3];
            body_box(p, i, dims, c_B);
            mb_point(kin, i, c_B, r_c, v_c);
            env_surface_force_N(e, of, r_c, v_c, kin->R_N_B[i], dims, Fs);
            add_world_wrench(kin, i, Fs, r_c, NULL, f[i]);
        }
    }
    /* massless chaser wings: rigid parts of the bus, they only add surface forces */
    const double *ad = &p->R[R_array_dim_C];
    if ((e->srp || e->drag) && ad[0] * ad[1] * ad[2] > 0.0 && p->k.array[0] < 0) {
        for (int s = -1; s <= 1; s += 2) {
            double c_B[3] = {0.0, s * 0.5 * (p->R[R_bus_dim_C + 1] + ad[1]), 0.0}, r_c[3], v_c[3], Fs[3];
            mb_point(kin, p->k.bus, c_B, r_c, v_c);
            env_surface_force_N(e, of, r_c, v_c, kin->R_N_B[p->k.bus], ad, Fs);
            add_world_wrench(kin, p->k.bus, Fs, r_c, NULL, f[p->k.bus]);
        }
    }
}

static void actuator_wrench(const plant_t *p, const mb_kin *kin, double *f_bus) {
    const double *R = p->R;
    double m[3], h_w[3], gyro[3];
    v3_cross(m, &p->k.r_Fcom_C[0], &R[R_F_C]);
    v3_add(f_bus, f_bus, m);
    v3_add(f_bus, f_bus, &R[R_tau_C]);
    v3_add(f_bus, f_bus, &R[R_tau_rw_C]);
    /* wheel momentum carried by the bus: -w x h (h is in C, rotating with it) */
    v3_copy(h_w, &R[R_h_rw_C]);
    v3_cross(gyro, kin->v[p->k.bus], h_w);
    v3_sub(f_bus, f_bus, gyro);
    v3_add(f_bus + 3, f_bus + 3, &R[R_F_C]);
}

/* SC1 target AOCS stand-in: PD on the attitude error to q_O_T_ref and the rate w.r.t. O */
static void target_hold(const plant_t *p, const mb_kin *kin, const orbit_frame *of, double *f_T) {
    const int t = p->k.target;
    double R_O_T[9], R_O_I[9], q_O_T[4], q_err[4], q_ref_c[4], w_OI_N[3], w_OI_T[3], w_TO_T[3];
    m3_transpose(R_O_I, of->R_I_O);
    m3_mul(R_O_T, R_O_I, kin->R_N_B[t]);
    quat_from_dcm(q_O_T, R_O_T);
    quat_conj(q_ref_c, p->k.q_O_T_ref);
    quat_mul(q_err, q_ref_c, q_O_T);  /* q_Tref_T */
    quat_canonical(q_err);
    m3_mul_v(w_OI_N, of->R_I_O, of->w_OI_O);
    m3t_mul_v(w_OI_T, kin->R_N_B[t], w_OI_N);
    v3_sub(w_TO_T, kin->v[t], w_OI_T);
    for (int i = 0; i < 3; i++)
        f_T[i] += -p->k.hold_kp[i] * 2.0 * q_err[1 + i] - p->k.hold_kd[i] * w_TO_T[i];
}

/* classical acceleration (world) of a body point minus the gravity applied there */
void plant_specific_force(const plant_t *p, const plant_aux *aux, int i, const double *r_B, double *f_B) {
    const mb_kin *k = &aux->kin;
    const double *w = k->v[i], *v = k->v[i] + 3, *a = k->a[i];
    double t1[3], t2[3], t3[3], acc[3], r_N[3], g_N[3], g_B[3];
    v3_cross(t1, a, r_B);              /* wdot x r */
    v3_cross(t2, w, r_B);
    v3_add(t2, t2, v);                 /* point velocity */
    v3_cross(t3, w, t2);               /* w x (v + w x r) */
    v3_add(acc, a + 3, t1);
    v3_add(acc, acc, t3);
    mb_point(k, i, r_B, r_N, NULL);
    env_gravity_N(&p->k.env, &aux->of, r_N, g_N);
    m3t_mul_v(g_B, k->R_N_B[i], g_N);
    v3_sub(f_B, acc, g_B);
}

int plant_slosh_update(plant_t *p) {
    int any = 0;
    for (int k = 0; k < 2; k++) any |= p->k.slosh[k] >= 0 && p->mb.b[p->k.slosh[k]].type == MB_BALL;
    if (!any) return 0;
    plant_aux aux;
    double xdot[PLANT_MAX_X];
    if (plant_derivatives(p, p->time, p->x, xdot, &aux) != 0) return -1;
    for (int k = 0; k < 2; k++) {
        const int s = p->k.slosh[k];
        if (s < 0 || p->mb.b[s].type != MB_BALL) continue;
        mb_body *b = &p->mb.b[s];
        double f[3];
        plant_specific_force(p, &aux, p->k.bus, b->Xtree.r, f);
        p->a_slosh[k] = v3_norm(f);
        /* viscous damping of the swing at zeta_slosh of the pendulum frequency
         * sqrt(a/L) the tank feels now (held over the step; no restoring force
         * and no damping in free drift) */
        const double L = p->k.slosh_L[k], w = sqrt(p->a_slosh[k] / L);
        b->d = 2.0 * p->R[R_zeta_slosh + k] * w * b->I.m * L * L * (1.0 + PENDULUM_BOB_INERTIA);
    }
    return 0;
}

int plant_derivatives(plant_t *p, double t, const double *x, double *xdot, plant_aux *aux) {
    const mb_model *m = &p->mb;
    const double *q = x, *v = x + m->nq;
    mb_kin *kin = &aux->kin;
    mb_kinematics(m, q, v, kin);
    const int io = plant_ix_orbit(p);
    env_orbit_frame(&p->k.env, t, x + io, &aux->of);
    double f[MB_MAXB][6];
    memset(f, 0, sizeof(double) * 6 * (size_t)m->nb);
    environment_wrenches(p, kin, &aux->of, f);
    actuator_wrench(p, kin, f[p->k.bus]);
    if (p->I[I_target_hold] && !p->captured) target_hold(p, kin, &aux->of, f[p->k.target]);
    double tau[MB_MAXV] = {0}, qj[7], qdj[7], tau_j[7];
    for (int j = 0; j < 7; j++) {
        const mb_body *b = &m->b[p->k.link[j]];
        qj[j] = q[b->iq];
        qdj[j] = v[b->iv];
    }
    const int id = plant_ix_drive(p);
    const double power = plant_drive_forces(p, qj, qdj, x + id, tau_j, xdot + id);
    plant_drive_gyro(p, kin, x + id, xdot + id, f);
    for (int j = 0; j < 7; j++) tau[m->b[p->k.link[j]].iv] = tau_j[j];
    for (int i = 0; i < m->nb; i++) {
        const mb_body *b = &m->b[i];
        if (b->type == MB_BALL) {
            /* pendulum: damp the swing, not the rod's spin about itself (d0 = c/|c| in the body) */
            if (b->d == 0.0) continue;
            const double *w = v + b->iv;
            double u[3];
            v3_scale(u, b->I.c, 1.0 / v3_norm(b->I.c));
            const double ws = v3_dot(w, u);
            for (int c = 0; c < 3; c++) tau[b->iv + c] += -b->d * (w[c] - ws * u[c]);
            continue;
        }
        if (b->type != MB_FREE && (b->k != 0.0 || b->d != 0.0))  /* joint springs: flex, slosh */
            for (int c = 0; c < b->nv; c++) tau[b->iv + c] += -b->k * q[b->iq + c] - b->d * v[b->iv + c];
    }
    if (mb_aba(m, kin, tau, (const double (*)[6])f, xdot + m->nq) != 0) {
        plant_error(p, "articulated inertia became singular at t = %g s", t);
        return -1;
    }
    mb_qdot(m, q, v, xdot);
    xdot[m->nq + m->nv] = power;
    env_orbit_derivative(&p->k.env, &aux->of, x + io, xdot + io);
    return 0;
}
