/* Harmonic-drive joints (drive_model = 1): per arm joint a rotor of reflected
 * inertia J_r = N^2 J_motor (motor rotor + wave generator, J_motor on the motor
 * shaft) coupled to the link through the gear's torsional spring and damper,
 * with friction on the rotor. Spong's reduced flexible-joint model (the
 * rotor's gyroscopic coupling with the carrying link is left out); all drive
 * quantities are taken at the joint side (motor angle / N):
 *
 *   J_r theta'' = tau_q - tau_gear - tau_fric(theta')
 *   tau_gear    = spring(theta - q) + c_gear (theta' - q')   -> acts on the link joint
 *   tau_fric(w) = (tau_coulomb + (tau_breakaway - tau_coulomb) exp(-(w/v_stribeck)^2))
 *                 tanh(w / v_fric_eps) + b_visc w
 *
 * spring(d) is the harmonic drive's piecewise-linear torsional stiffness of
 * the catalogues (odd in d, continuous): k_gear (K1) up to the torque
 * T1_gear, k_gear2 (K2) from T1_gear to T2_gear, k_gear3 (K3) above;
 * T1_gear = 0 is a linear spring at k_gear.
 *
 * tau_q is what the drive electronics deliver at the gear output (N kt i, the
 * joint_motors unit). The states [theta (7), theta' (7)] follow the reference
 * orbit's in x. drive_model = 0: the joints are ideal torque sources (tau_q
 * straight onto the link), no states.
 *
 * rotor_gyro (off by default): the rotors' spin momentum. Rotor j spins
 * relative to the body that carries its stator (the parent of link j) at
 * N theta' about the joint axis a (fixed in that body): h_j = J_motor N theta' a.
 * The reduced model gives the carrier only -tau_gear; the stator, the friction
 * and the gear housing together give it -tau_gear - J_motor N theta'' a, and a
 * carrier turning at w sees the spinning rotor as -w x h. With the option the
 * carrier gets -dh/dt = -(J_motor N theta'' a + w x h) as an external torque and
 * L_tot_* count h, so the total angular momentum is conserved with the rotors
 * in it. The rotor's own equation keeps Spong's approximation: the carrier's
 * acceleration about a (J_motor N a.w', 1/N of the rotor's inertia term) and
 * its a.w in the rotor's absolute spin are left out, so E_tot stays the
 * reduced model's energy (not exact with the option on). */
#include "plant.h"

int plant_drive_nx(const plant_t *p) { return p->I[I_drive_model] == 1 ? 2 * 7 : 0; }

static double reflected_inertia(const plant_t *p, int j) {
    const double N = p->R[R_gear_ratio + j];
    return N * N * p->R[R_J_motor + j];
}

static double friction(const plant_t *p, int j, double w) {
    const double *R = p->R;
    const double vs = R[R_v_stribeck + j];
    const double level = R[R_tau_coulomb + j] + (R[R_tau_breakaway + j] - R[R_tau_coulomb + j]) * exp(-(w / vs) * (w / vs));
    return level * tanh(w / R[R_v_fric_eps]) + R[R_b_visc + j] * w;
}

/* the spring's deflections at T1 and T2 (joint side, rad) */
static void knee_deflections(const plant_t *p, int j, double *d1, double *d2) {
    const double *R = p->R;
    *d1 = R[R_T1_gear + j] / R[R_k_gear + j];
    *d2 = *d1 + (R[R_T2_gear + j] - R[R_T1_gear + j]) / R[R_k_gear2 + j];
}

/* the gear spring's torque at deflection d (rotor minus link), and its stored
 * energy (the integral of the torque over the deflection) */
double plant_gear_spring(const plant_t *p, int j, double d, double *energy) {
    const double *R = p->R, K1 = R[R_k_gear + j], a = fabs(d);
    double d1, d2, torque, E;
    if (R[R_T1_gear + j] <= 0.0 || a <= (knee_deflections(p, j, &d1, &d2), d1)) {
        torque = K1 * a;
        E = 0.5 * K1 * a * a;
    } else if (a <= d2) {
        const double x = a - d1;
        torque = R[R_T1_gear + j] + R[R_k_gear2 + j] * x;
        E = 0.5 * R[R_T1_gear + j] * d1 + R[R_T1_gear + j] * x + 0.5 * R[R_k_gear2 + j] * x * x;
    } else {
        const double x = a - d2;
        torque = R[R_T2_gear + j] + R[R_k_gear3 + j] * x;
        E = 0.5 * R[R_T1_gear + j] * d1 + 0.5 * (R[R_T1_gear + j] + R[R_T2_gear + j]) * (d2 - d1)
            + R[R_T2_gear + j] * x + 0.5 * R[R_k_gear3 + j] * x * x;
    }
    if (energy) *energy = E;
    return d < 0.0 ? -torque : torque;
}

/* the stiffest segment of joint j's spring (the gear mode's highest
 * frequency): its stiffness, and the parameter that gives it */
static double k_gear_max(const plant_t *p, int j, const char **name) {
    const double *R = p->R;
    double k = R[R_k_gear + j];
    *name = "k_gear";
    if (R[R_T1_gear + j] > 0.0) {
        if (R[R_k_gear2 + j] > k) { k = R[R_k_gear2 + j]; *name = "k_gear2"; }
        if (R[R_k_gear3 + j] > k) { k = R[R_k_gear3 + j]; *name = "k_gear3"; }
    }
    return k;
}

/* gear torque between rotor and link j (joint side) */
static double gear_torque(const plant_t *p, int j, double q, double qd, double th, double thd) {
    return plant_gear_spring(p, j, th - q, NULL) + p->R[R_c_gear + j] * (thd - qd);
}

/* joint forces on the links (tau_link, indexed by joint) and the drive-state
 * derivative; returns the motors' power (tau_q times the rotor rate) */
double plant_drive_forces(const plant_t *p, const double *q_link, const double *qd_link,
                          const double *xd, double *tau_link, double *xd_dot) {
    const double *tau_m = &p->R[R_tau_q];
    if (p->I[I_drive_model] != 1) {
        double power = 0.0;
        for (int j = 0; j < 7; j++) {
            tau_link[j] = tau_m[j];
            power += tau_m[j] * qd_link[j];
        }
        return power;
    }
    const double *th = xd, *thd = xd + 7;
    double power = 0.0;
    for (int j = 0; j < 7; j++) {
        const double tg = gear_torque(p, j, q_link[j], qd_link[j], th[j], thd[j]);
        tau_link[j] = tg;
        xd_dot[j] = thd[j];
        xd_dot[7 + j] = (tau_m[j] - tg - friction(p, j, thd[j])) / reflected_inertia(p, j);
        power += tau_m[j] * thd[j];
    }
    return power;
}

/* rotor j's spin axis in the frame of the body carrying it: the joint axis,
 * fixed in the joint frame, rotated back through Xtree (X_J_P: a_J = E a_P) */
static void rotor_axis(const mb_body *b, double *a_P) { m3t_mul_v(a_P, b->Xtree.E, b->axis); }

static int rotor_gyro_on(const plant_t *p) { return p->I[I_drive_model] == 1 && p->I[I_rotor_gyro]; }

/* rotor_gyro: each carrier's torque -(J_motor N theta'' a + w x h), added to
 * the body wrenches f (body coordinates, [n; f]); xd_dot from plant_drive_forces */
void plant_drive_gyro(const plant_t *p, const mb_kin *kin, const double *xd, const double *xd_dot,
                      double (*f)[6]) {
    if (!rotor_gyro_on(p)) return;
    const mb_model *m = &p->mb;
    for (int j = 0; j < 7; j++) {
        const mb_body *b = &m->b[p->k.link[j]];
        const double JN = p->R[R_J_motor + j] * p->R[R_gear_ratio + j];
        double a[3], h[3], wxh[3];
        rotor_axis(b, a);
        v3_scale(h, a, JN * xd[7 + j]);
        v3_cross(wxh, kin->v[b->parent], h);
        for (int c = 0; c < 3; c++) f[b->parent][c] -= JN * xd_dot[7 + j] * a[c] + wxh[c];
    }
}

/* rotor_gyro: the rotors' spin momentum in world axes, added to L_N */
void plant_drive_momentum(const plant_t *p, const mb_kin *kin, double *L_N) {
    if (!rotor_gyro_on(p)) return;
    const mb_model *m = &p->mb;
    const double *thd = p->x + plant_ix_drive(p) + 7;
    for (int j = 0; j < 7; j++) {
        const mb_body *b = &m->b[p->k.link[j]];
        double a[3], h[3], h_N[3];
        rotor_axis(b, a);
        v3_scale(h, a, p->R[R_J_motor + j] * p->R[R_gear_ratio + j] * thd[j]);
        m3_mul_v(h_N, kin->R_N_B[b->parent], h);
        v3_add(L_N, L_N, h_N);
    }
}

void plant_drive_initial(plant_t *p, int ix) {
    if (p->I[I_drive_model] != 1) return;
    for (int j = 0; j < 7; j++) {   /* gear unloaded, rotor moving with the link */
        p->x[ix + j] = p->R[R_q0 + j];
        p->x[ix + 7 + j] = p->R[R_qd0 + j];
    }
}

/* outputs: motor side (as seen at the joint), gear torque, and the drives'
 * stored energy (rotor kinetic + gear spring) */
double plant_drive_outputs(plant_t *p, const double *q_link, const double *qd_link) {
    double *R = p->R;
    if (p->I[I_drive_model] != 1) {
        for (int j = 0; j < 7; j++) {
            R[R_q_motor + j] = q_link[j];
            R[R_qd_motor + j] = qd_link[j];
            R[R_tau_gear + j] = R[R_tau_q + j];
        }
        return 0.0;
    }
    const double *xd = p->x + plant_ix_drive(p), *th = xd, *thd = xd + 7;
    double E = 0.0;
    for (int j = 0; j < 7; j++) {
        R[R_q_motor + j] = th[j];
        R[R_qd_motor + j] = thd[j];
        R[R_tau_gear + j] = gear_torque(p, j, q_link[j], qd_link[j], th[j], thd[j]);
        double E_spring;
        plant_gear_spring(p, j, th[j] - q_link[j], &E_spring);
        E += 0.5 * reflected_inertia(p, j) * thd[j] * thd[j] + E_spring;
    }
    return E;
}

/* The gear modes are the stiffest part of the plant. Each joint's two-mass
 * frequency w_j = sqrt(k_j (1/J_r + (H^-1)_jj)), k_j its spring's stiffest
 * segment (K1, or K2/K3 above the knees), H the tree's joint-space
 * inertia now, is the frequency its gear rings at when the others are locked
 * (for the light wrist it is the system's highest mode, tests/test_drives.py).
 * An explicit sub-step is stable on the imaginary axis up to w h = sqrt(3)
 * (Bogacki-Shampine) or 2 sqrt(2) (RK4): refuse a drive set the sub-step
 * cannot carry rather than let it blow up. Returns the highest w_j (rad/s). */
int plant_drive_check(plant_t *p, double *w_max) {
    *w_max = 0.0;
    if (p->I[I_drive_model] != 1) return 0;
    const mb_model *m = &p->mb;
    mb_kin kin;
    double zero[MB_MAXV] = {0}, H[MB_MAXV * MB_MAXV];
    mb_kinematics(m, p->x, zero, &kin);
    mb_crba(m, &kin, H);
    if (chol_factor(H, m->nv) != 0) {
        plant_error(p, "internal: joint-space inertia not positive definite at t = %g s", p->time);
        return -1;
    }
    int worst = 0;
    const char *name, *worst_name = "k_gear";
    for (int j = 0; j < 7; j++) {
        double e[MB_MAXV] = {0};
        const int iv = m->b[p->k.link[j]].iv;
        e[iv] = 1.0;
        chol_solve(H, m->nv, e);
        const double w = sqrt(k_gear_max(p, j, &name) * (1.0 / reflected_inertia(p, j) + e[iv]));
        if (w > *w_max) { *w_max = w; worst = j; worst_name = name; }
    }
    const double h_sub = p->R[R_h_int], limit = p->I[I_integrator] == 1 ? sqrt(3.0) : 2.0 * sqrt(2.0);
    if (*w_max * h_sub > limit) {
        plant_error(p, "parameter %s[%d] = %g N.m/rad: the gear mode of joint %d at %.0f Hz needs h_int <= %.3g s "
                    "(now %g s)", worst_name, worst + 1, k_gear_max(p, worst, &name), worst + 1, *w_max / (2.0 * M_PI),
                    limit / *w_max, h_sub);
        return -1;
    }
    return 0;
}
