/* Parameters -> multibody tree (chaser bus, 7 links, slosh masses, target,
 * panels) and the initial state. Body order: bus, links 1..7, slosh masses
 * (ball or 3-D translation joints), chaser wings, target, panels; parent < child in both the free (two roots) and the
 * stacked (target fixed to link 7) trees, so capture keeps the indices. */
#include "plant.h"

static void xf_translation(xform *X, const double *r) { xf_identity(X); v3_copy(X->r, r); }

static void xf_placement(xform *X, const double *r_P, const double *q_P_J) {
    double R[9];
    quat_to_dcm(R, q_P_J);
    m3_transpose(X->E, R);
    v3_copy(X->r, r_P);
}

static void cylinder(rbi *I, double m, double radius, double length, double com_z) {
    I->m = m;
    v3_set(I->c, 0.0, 0.0, com_z);
    memset(I->Ic, 0, sizeof I->Ic);
    I->Ic[0] = I->Ic[4] = m * (3.0 * radius * radius + length * length) / 12.0;
    I->Ic[8] = 0.5 * m * radius * radius;
}

static void box(rbi *I, double m, const double *d, const double *c) {
    I->m = m;
    v3_copy(I->c, c);
    memset(I->Ic, 0, sizeof I->Ic);
    I->Ic[0] = m * (d[1] * d[1] + d[2] * d[2]) / 12.0;
    I->Ic[4] = m * (d[0] * d[0] + d[2] * d[2]) / 12.0;
    I->Ic[8] = m * (d[0] * d[0] + d[1] * d[1]) / 12.0;
}

static int n_slosh(const plant_t *p) { return p->I[I_slosh_enabled] ? p->I[I_n_tanks] : 0; }

static const double *tank_centre(const plant_t *p, int k) {
    return &p->R[k == 0 ? R_r_tank1_C : R_r_tank2_C];
}

static int pendulum(const plant_t *p) { return p->I[I_slosh_model] == 1; }

/* where slosh mass k sits at rest, in C: the tank centre (spring-mass) or the
 * hinge at the tank centre plus L along the initial rod direction (pendulum) */
static void slosh_rest_point(const plant_t *p, int k, double *r) {
    v3_copy(r, tank_centre(p, k));
    if (pendulum(p)) v3_axpy(r, p->k.slosh_L[k], &p->R[R_d_slosh0_C + 3 * k]);
}

/* chaser wing s (0: +y_C, 1: -y_C) as a box in its hinge frame (a translation
 * to the wing root on the bus face); 0 when the wings are massless */
static int wing(const plant_t *p, int s, rbi *I, double *root) {
    const double *R = p->R, *ad = &R[R_array_dim_C], side = s == 0 ? 1.0 : -1.0;
    if (!(R[R_m_array] > 0.0) || !(ad[0] * ad[1] * ad[2] > 0.0)) return 0;
    const double c[3] = {0.0, side * 0.5 * ad[1], 0.0};
    v3_set(root, 0.0, side * 0.5 * R[R_bus_dim_C + 1], 0.0);
    box(I, R[R_m_array], ad, c);
    return 1;
}

/* remove a body (inertia about its CoM Ic, CoM r in C) from the running totals */
static void remove_mass(double *m, double *mc, double *IO, double mb, const double *r, const double *Ic) {
    *m -= mb;
    v3_axpy(mc, -mb, r);
    const double rr = v3_dot(r, r);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) IO[3 * i + j] -= mb * ((i == j ? rr : 0.0) - r[i] * r[j]) + (Ic ? Ic[3 * i + j] : 0.0);
}

/* rigid bus = Table 4 totals minus the moving slosh point masses at rest and
 * the flexible wings at rest */
static int rigid_bus(plant_t *p, rbi *I) {
    const double *R = p->R;
    double m = R[R_m_C], c[3], Itot[9];
    v3_copy(c, &R[R_r_Ccom_C]);
    inertia3_from6(Itot, &R[R_I_C_C]);
    /* inertia about C: I + m (|c|^2 1 - c c^T) */
    double IO[9];
    for (int i = 0; i < 9; i++) IO[i] = Itot[i];
    double mc[3];
    v3_scale(mc, c, m);
    /* remove the moving masses about C (and add the total's parallel-axis term below) */
    for (int k = 0; k < n_slosh(p); k++) {
        double r[3];
        slosh_rest_point(p, k, r);
        remove_mass(&m, mc, IO, R[R_m_slosh + k], r, NULL);
    }
    for (int s = 0; s < 2; s++) {
        rbi W;
        double root[3], r[3];
        if (!wing(p, s, &W, root)) continue;
        v3_add(r, root, W.c);
        remove_mass(&m, mc, IO, W.m, r, W.Ic);
    }
    if (!(m > 0.0)) {
        plant_error(p, "m_C (%g kg) must exceed the slosh masses and the two wings (2 m_array)", R[R_m_C]);
        return -1;
    }
    const double M = R[R_m_C], cc = v3_dot(c, c);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) IO[3 * i + j] += M * ((i == j ? cc : 0.0) - c[i] * c[j]);
    double cr[3];
    v3_scale(cr, mc, 1.0 / m);
    const double crr = v3_dot(cr, cr);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) IO[3 * i + j] -= m * ((i == j ? crr : 0.0) - cr[i] * cr[j]);
    double L[9];
    memcpy(L, IO, sizeof L);
    if (chol_factor(L, 3) != 0) {
        plant_error(p, "rigid bus inertia (I_C_C minus the slosh masses at their rest points and the wings) is not positive definite");
        return -1;
    }
    I->m = m;
    v3_copy(I->c, cr);
    memcpy(I->Ic, IO, sizeof IO);
    return 0;
}

static int add_body(plant_t *p, int parent, int type, const double *axis, const xform *Xtree,
                    const rbi *I, double k, double d) {
    mb_model *m = &p->mb;
    if (m->nb >= MB_MAXB) return -1;
    mb_body *b = &m->b[m->nb];
    memset(b, 0, sizeof *b);
    b->parent = parent;
    b->type = type;
    if (axis) v3_copy(b->axis, axis);
    if (Xtree) b->Xtree = *Xtree; else xf_identity(&b->Xtree);
    b->I = *I;
    b->k = k;
    b->d = d;
    return m->nb++;
}

static void build_arm(plant_t *p) {
    const double *R = p->R, *l = &R[R_l_arm];
    static const double ez[3] = {0, 0, 1}, ey[3] = {0, 1, 0};
    /* offsets along the previous z and carried segment per body (0: housing) */
    const double offset[7] = {0.0, l[0], 0.0, l[1], l[2], 0.0, l[3]};
    const double segment[7] = {l[0], 0.0, l[1], l[2], 0.0, l[3], l[4]};
    const double radius = R[R_r_link];
    int parent = p->k.bus;
    for (int j = 0; j < 7; j++) {
        xform X;
        if (j == 0) xf_placement(&X, &R[R_r_A0_C], &R[R_q_C_A0]);
        else { double r[3] = {0.0, 0.0, offset[j]}; xf_translation(&X, r); }
        rbi I;
        const double len = segment[j] > 0.0 ? segment[j] : 2.0 * radius;
        cylinder(&I, R[R_m_link + j], radius, len, 0.5 * segment[j]);
        parent = add_body(p, parent, MB_REV, (j % 2 == 0) ? ez : ey, &X, &I, 0.0, 0.0);
        p->k.link[j] = parent;
    }
    p->k.l_ee = l[4];
}

static void build_slosh(plant_t *p) {
    for (int k = 0; k < 2; k++) p->k.slosh[k] = -1;
    for (int k = 0; k < n_slosh(p) && pendulum(p); k++) {
        /* a point mass on a massless rod of length L from a ball joint at the
         * tank centre (joint axes = C's; the rod along d_slosh0_C at q = 1).
         * The bob gets a small isotropic inertia (a sphere of radius 0.016 L,
         * 1e-4 m L^2) so the rod's own spin, which nothing drives, keeps a
         * finite inertia; it shifts the swing frequency by 5e-5. */
        const double m = p->R[R_m_slosh + k], L = p->k.slosh_L[k];
        xform X;
        xf_translation(&X, tank_centre(p, k));
        rbi bob = {0};
        bob.m = m;
        v3_scale(bob.c, &p->R[R_d_slosh0_C + 3 * k], L);
        bob.Ic[0] = bob.Ic[4] = bob.Ic[8] = PENDULUM_BOB_INERTIA * m * L * L;
        /* damping is set each step from the acceleration the tank feels (dynamics.c) */
        p->k.slosh[k] = add_body(p, p->k.bus, MB_BALL, NULL, &X, &bob, 0.0, 0.0);
    }
    for (int k = 0; k < n_slosh(p) && !pendulum(p); k++) {
        const double m = p->R[R_m_slosh + k], w = 2.0 * M_PI * p->R[R_f_slosh + k];
        const double stiff = m * w * w, damp = 2.0 * p->R[R_zeta_slosh + k] * w * m;
        xform X;
        xf_translation(&X, tank_centre(p, k));
        /* a point mass on a 3-D translation joint along x, y, z of C: an
         * isotropic spring-mass-damper */
        rbi point = {0};
        point.m = m;
        p->k.slosh[k] = add_body(p, p->k.bus, MB_TRANS3, NULL, &X, &point, stiff, damp);
    }
}

/* chaser wings: hinge about x_C at the root on the +-y_C faces (lumped
 * out-of-plane bending mode, as the target's panels) */
static void build_arrays(plant_t *p) {
    static const double ex[3] = {1, 0, 0};
    for (int s = 0; s < 2; s++) {
        rbi W;
        double root[3];
        p->k.array[s] = -1;
        if (!wing(p, s, &W, root)) continue;
        xform X;
        xf_translation(&X, root);
        const double d = fabs(W.c[1]), I_hinge = W.Ic[0] + W.m * d * d, w = 2.0 * M_PI * p->R[R_f_array];
        p->k.array[s] = add_body(p, p->k.bus, p->I[I_flex_enabled] ? MB_REV : MB_FIXED, ex, &X, &W,
                                 I_hinge * w * w, 2.0 * p->R[R_zeta_array] * w * I_hinge);
    }
}

static void build_target(plant_t *p, int stacked) {
    const double *R = p->R;
    rbi I;
    I.m = R[R_m_T] - 2.0 * R[R_m_panel];
    v3_copy(I.c, &R[R_r_Tcom_T]);  /* T stays the bus centre: geometry is placed from it */
    inertia3_from6(I.Ic, &R[R_I_Tbus_T]);
    if (stacked) {
        xform X;
        m3_transpose(X.E, p->R_7_T);
        v3_copy(X.r, p->r_T_7);
        p->k.target = add_body(p, p->k.link[6], MB_FIXED, NULL, &X, &I, 0.0, 0.0);
    } else {
        p->k.target = add_body(p, -1, MB_FREE, NULL, NULL, &I, 0.0, 0.0);
    }
    /* panels: hinge about x_T at the beam root on the +-y faces (lumped bending mode) */
    static const double ex[3] = {1, 0, 0};
    const double *pd = &R[R_panel_dim];
    const double d = R[R_l_beam] + 0.5 * pd[1];
    for (int s = 0; s < 2; s++) {
        p->k.panel[s] = -1;
        if (R[R_m_panel] <= 0.0) continue;
        const double side = s == 0 ? 1.0 : -1.0;
        double root[3] = {0.0, side * 0.5 * R[R_bus_dim_T + 1], 0.0}, c[3] = {0.0, side * d, 0.0};
        xform X;
        xf_translation(&X, root);
        rbi P;
        box(&P, R[R_m_panel], pd, c);
        const double I_hinge = P.Ic[0] + P.m * d * d, w = 2.0 * M_PI * R[R_f_flex];
        const int flex = p->I[I_flex_enabled];
        p->k.panel[s] = add_body(p, p->k.target, flex ? MB_REV : MB_FIXED, ex, &X, &P,
                                 I_hinge * w * w, 2.0 * R[R_zeta_flex] * w * I_hinge);
    }
}

int plant_build_tree(plant_t *p, int stacked) {
    memset(&p->mb, 0, sizeof p->mb);
    rbi bus;
    if (rigid_bus(p, &bus) != 0) return -1;
    p->k.bus = add_body(p, -1, MB_FREE, NULL, NULL, &bus, 0.0, 0.0);
    build_arm(p);
    build_slosh(p);
    build_arrays(p);
    build_target(p, stacked);
    if (mb_finalize(&p->mb) != 0) {
        plant_error(p, "internal: multibody tree too large or malformed");
        return -1;
    }
    p->nx = p->mb.nq + p->mb.nv + 1 + ENV_NX + plant_drive_nx(p);
    return 0;
}

/* CoM of the target with its panels at rest, relative to T, in T */
static void target_com_T(const plant_t *p, double *c_T) {
    const mb_body *tgt = &p->mb.b[p->k.target];
    double m = tgt->I.m;
    v3_scale(c_T, tgt->I.c, m);
    for (int s = 0; s < 2; s++) {
        if (p->k.panel[s] < 0) continue;
        const mb_body *b = &p->mb.b[p->k.panel[s]];
        double c[3];
        v3_add(c, b->Xtree.r, b->I.c);  /* panel frames are only translated from T */
        v3_axpy(c_T, b->I.m, c);
        m += b->I.m;
    }
    v3_scale(c_T, c_T, 1.0 / m);
}

/* free-joint state of a body from its pose and twist relative to O */
static void free_state_from_O(const orbit_frame *of, const double *r_O, const double *v_O,
                              const double *q_O_B, const double *w_BO_B, double *q, double *v) {
    double r_N[3], wxr[3], vO[3], v_N[3], q_I_O[4], R_B_N[9], R_N_B[9], w_OI_N[3], w_OI_B[3];
    m3_mul_v(r_N, of->R_I_O, r_O);
    v3_cross(wxr, of->w_OI_O, r_O);
    v3_add(vO, v_O, wxr);
    m3_mul_v(v_N, of->R_I_O, vO);
    quat_from_dcm(q_I_O, of->R_I_O);
    v3_copy(q, r_N);
    quat_mul(q + 3, q_I_O, q_O_B);
    quat_normalize(q + 3);
    quat_to_dcm(R_N_B, q + 3);
    m3_transpose(R_B_N, R_N_B);
    m3_mul_v(w_OI_N, of->R_I_O, of->w_OI_O);
    m3_mul_v(w_OI_B, R_B_N, w_OI_N);
    v3_add(v, w_BO_B, w_OI_B);
    m3_mul_v(v + 3, R_B_N, v_N);
}

void plant_initial_state(plant_t *p) {
    const double *R = p->R;
    const mb_model *m = &p->mb;
    double *q = p->x, *v = p->x + m->nq;
    memset(p->x, 0, sizeof p->x);
    orbit_frame of;
    /* the reference point starts on the circular orbit (zero deviation) */
    env_orbit_frame(&p->k.env, p->time, p->x + plant_ix_orbit(p), &of);
    const mb_body *bus = &m->b[p->k.bus], *tgt = &m->b[p->k.target];
    free_state_from_O(&of, &R[R_r_C_O0], &R[R_v_C_O0], &R[R_q_O_C0], &R[R_w_CO_C0], q + bus->iq, v + bus->iv);
    free_state_from_O(&of, &R[R_r_T_O0], &R[R_v_T_O0], &R[R_q_O_T0], &R[R_w_TO_T0], q + tgt->iq, v + tgt->iv);
    /* v_T_O0 is the velocity of the target's CoM relative to O (a tumbling target
     * spins about its CoM, not about T): the free joint holds T's, which differs by
     * -w_TO x c (the orbit rate's share cancels in the change to inertial) */
    double c_T[3], wxc[3];
    target_com_T(p, c_T);
    v3_cross(wxc, &R[R_w_TO_T0], c_T);
    v3_axpy(v + tgt->iv + 3, -1.0, wxc);
    for (int j = 0; j < 7; j++) {
        const mb_body *b = &m->b[p->k.link[j]];
        q[b->iq] = R[R_q0 + j];
        v[b->iv] = R[R_qd0 + j];
    }
    for (int k = 0; k < 2; k++) {
        if (p->k.slosh[k] >= 0 && m->b[p->k.slosh[k]].type == MB_BALL)
            q[m->b[p->k.slosh[k]].iq] = 1.0;  /* rod along d_slosh0_C, at rest relative to the bus */
        else if (p->k.slosh[k] >= 0)
            for (int a = 0; a < 3; a++) {
                const mb_body *b = &m->b[p->k.slosh[k]];
                q[b->iq + a] = R[R_u_slosh0 + 3 * k + a];
                v[b->iv + a] = R[R_ud_slosh0 + 3 * k + a];
            }
        if (p->k.panel[k] >= 0 && m->b[p->k.panel[k]].nq == 1) {
            const mb_body *b = &m->b[p->k.panel[k]];
            q[b->iq] = R[R_theta_flex0 + k];
            v[b->iv] = R[R_thetad_flex0 + k];
        }
    }
    p->x[m->nq + m->nv] = 0.0;  /* W_joint */
    plant_drive_initial(p, plant_ix_drive(p));
}
