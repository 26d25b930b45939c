/* Parameter validation: one clear message naming the variable, before anything
 * is built (FMI: Error, not a crash). */
#include <stdarg.h>
#include <stdio.h>
#include "plant.h"

void plant_error(plant_t *p, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->msg, PLANT_MSG, fmt, ap);
    va_end(ap);
}

/* "name" for scalars, "name[i]" (1-based, as the FMU variable) for vectors */
static const char *scalar_name(char *buf, size_t size, const char *name, int n, int i) {
    if (n == 1) snprintf(buf, size, "%s", name);
    else snprintf(buf, size, "%s[%d]", name, i + 1);
    return buf;
}

static int unit_vector(plant_t *p, int idx, int n, const char *name) {
    double s = 0.0;
    for (int i = 0; i < n; i++) s += p->R[idx + i] * p->R[idx + i];
    if (!(s > 1e-24)) {
        plant_error(p, "parameter %s must be a non-zero %s", name, n == 4 ? "quaternion" : "vector");
        return -1;
    }
    s = sqrt(s);
    for (int i = 0; i < n; i++) p->R[idx + i] /= s;
    return 0;
}

static int spd_inertia(plant_t *p, int idx, const char *name) {
    double I[9];
    if (inertia3_from6(I, &p->R[idx]) != 0) {
        plant_error(p, "parameter %s is not a positive-definite inertia [%g %g %g %g %g %g]", name,
                    p->R[idx], p->R[idx + 1], p->R[idx + 2], p->R[idx + 3], p->R[idx + 4], p->R[idx + 5]);
        return -1;
    }
    return 0;
}

static int all_finite(plant_t *p) {
    for (int i = 0; i < N_REAL; i++)
        if (!isfinite(p->R[i])) {
            plant_error(p, "a Real variable (index %d) is not finite", i);
            return -1;
        }
    return 0;
}

/* The rule of a Real parameter, one row each in the tables below, checked in
 * their order: elements first..first+n-1 of the variable at R[idx] (size
 * elements) are > 0 or >= 0, or not 0 (GIVEN: the neutral default 0 means the
 * scenario did not give the value), or the whole variable is a positive-definite
 * inertia (6 entries) or a unit vector/quaternion (normalised here). */
enum { POSITIVE, NON_NEGATIVE, GIVEN, INERTIA, UNIT };
typedef struct { int rule, idx, size, first, n; const char *name, *why; } param_rule;
#define ALL(rule, var, size) {rule, R_##var, size, 0, size, #var, ""}

static int check(plant_t *p, const param_rule *r) {
    if (r->rule == INERTIA) return spd_inertia(p, r->idx, r->name);
    if (r->rule == UNIT) return unit_vector(p, r->idx, r->size, r->name);
    for (int i = r->first; i < r->first + r->n; i++) {
        const double x = p->R[r->idx + i];
        char buf[64];
        if (r->rule == GIVEN) {
            if (x != 0.0) continue;
            plant_error(p, "parameter %s is not given (0, its default): %s", scalar_name(buf, sizeof buf, r->name,
                        r->size, i), r->why);
            return -1;
        }
        if (r->rule == POSITIVE ? !(x > 0.0) : !(x >= 0.0)) {
            plant_error(p, "parameter %s must be %s 0 (got %g)", scalar_name(buf, sizeof buf, r->name, r->size, i),
                        r->rule == POSITIVE ? ">" : ">=", x);
            return -1;
        }
    }
    return 0;
}

static int check_all(plant_t *p, const param_rule *rules, size_t n) {
    for (size_t k = 0; k < n; k++)
        if (check(p, &rules[k]) != 0) return -1;
    return 0;
}

/* an Integer parameter that is 0 or 1, each with its meaning */
static int zero_or_one(plant_t *p, int idx, const char *name, const char *zero, const char *one) {
    if (p->I[idx] == 0 || p->I[idx] == 1) return 0;
    plant_error(p, "parameter %s must be 0 (%s) or 1 (%s), got %d", name, zero, one, p->I[idx]);
    return -1;
}

#define CHECK(expr) do { if ((expr) != 0) return -1; } while (0)
#define CHECK_ALL(rules) CHECK(check_all(p, rules, sizeof rules / sizeof rules[0]))

static const param_rule CHASER[] = {
    ALL(POSITIVE, m_C, 1), ALL(INERTIA, I_C_C, 6), ALL(POSITIVE, bus_dim_C, 3), ALL(NON_NEGATIVE, array_dim_C, 3),
    ALL(NON_NEGATIVE, m_array, 1), ALL(POSITIVE, f_array, 1), ALL(NON_NEGATIVE, zeta_array, 1),
    ALL(NON_NEGATIVE, l_arm, 5), {POSITIVE, R_l_arm, 5, 1, 2, "l_arm"},   /* l1, l2 */
    ALL(POSITIVE, m_link, 7), ALL(POSITIVE, r_link, 1), ALL(UNIT, q_C_A0, 4),
};
#define DRIVE_DATA(var) {GIVEN, R_##var, 7, 0, 7, #var, "drive_model 1 needs each joint's drive data"}
static const param_rule DRIVES[] = {   /* drive_model 1 */
    DRIVE_DATA(gear_ratio), DRIVE_DATA(J_motor), DRIVE_DATA(k_gear), DRIVE_DATA(v_stribeck),
    ALL(POSITIVE, gear_ratio, 7), ALL(POSITIVE, J_motor, 7), ALL(POSITIVE, k_gear, 7), ALL(NON_NEGATIVE, c_gear, 7),
    ALL(NON_NEGATIVE, tau_coulomb, 7), ALL(NON_NEGATIVE, tau_breakaway, 7), ALL(POSITIVE, v_stribeck, 7),
    ALL(NON_NEGATIVE, b_visc, 7), ALL(POSITIVE, v_fric_eps, 1), ALL(NON_NEGATIVE, T1_gear, 7),
};

/* a stiffening gear spring (T1_gear > 0: drives.c): its other segments */
static int gear_knees(plant_t *p) {
    const double *R = p->R;
    for (int j = 0; j < 7; j++) {
        if (R[R_T1_gear + j] == 0.0) continue;
        if (!(R[R_k_gear2 + j] > 0.0) || !(R[R_k_gear3 + j] > 0.0)) {
            plant_error(p, "parameter %s[%d] must be > 0 (got %g) with T1_gear[%d] = %g N.m",
                        R[R_k_gear2 + j] > 0.0 ? "k_gear3" : "k_gear2", j + 1,
                        R[R_k_gear2 + j] > 0.0 ? R[R_k_gear3 + j] : R[R_k_gear2 + j], j + 1, R[R_T1_gear + j]);
            return -1;
        }
        if (!(R[R_T2_gear + j] > R[R_T1_gear + j])) {
            plant_error(p, "parameter T2_gear[%d] = %g N.m must exceed T1_gear[%d] = %g N.m", j + 1,
                        R[R_T2_gear + j], j + 1, R[R_T1_gear + j]);
            return -1;
        }
    }
    return 0;
}
static const param_rule TARGET_MASSES[] = {ALL(POSITIVE, m_T, 1), ALL(NON_NEGATIVE, m_panel, 1)};
static const param_rule TARGET_ENVIRONMENT[] = {
    ALL(INERTIA, I_Tbus_T, 6), ALL(POSITIVE, bus_dim_T, 3), ALL(NON_NEGATIVE, panel_dim, 3),
    ALL(NON_NEGATIVE, l_beam, 1), ALL(POSITIVE, f_flex, 1), ALL(NON_NEGATIVE, zeta_flex, 1), ALL(UNIT, q_T_G, 4),
    ALL(POSITIVE, hold_wn, 1), ALL(NON_NEGATIVE, hold_zeta, 1), ALL(POSITIVE, orbit_alt, 1),
    ALL(NON_NEGATIVE, mu_sun, 1), ALL(NON_NEGATIVE, mu_moon, 1), ALL(POSITIVE, mu_E, 1), ALL(POSITIVE, R_E, 1),
    ALL(UNIT, sun_dir_I, 3), ALL(NON_NEGATIVE, P_srp, 1), ALL(NON_NEGATIVE, C_r, 1), ALL(NON_NEGATIVE, rho_ref, 1),
    ALL(POSITIVE, H_scale, 1), ALL(NON_NEGATIVE, C_d, 1), ALL(POSITIVE, cap_pos_tol, 1),
    ALL(POSITIVE, cap_vel_tol, 1), ALL(NON_NEGATIVE, contact_margin, 1), ALL(POSITIVE, h_int, 1),
};
static const param_rule INITIAL_ATTITUDES[] = {ALL(UNIT, q_O_C0, 4), ALL(UNIT, q_O_T0, 4)};

int plant_validate(plant_t *p) {
    double *R = p->R;
    CHECK(all_finite(p));
    CHECK_ALL(CHASER);
    CHECK(zero_or_one(p, I_drive_model, "drive_model", "ideal joints", "harmonic drives"));
    if (p->I[I_drive_model] == 1) {
        CHECK_ALL(DRIVES);
        CHECK(gear_knees(p));
    }
    if (p->I[I_n_tanks] < 0 || p->I[I_n_tanks] > 2) {
        plant_error(p, "parameter n_tanks must be 0, 1 or 2 (got %d)", p->I[I_n_tanks]);
        return -1;
    }
    CHECK(zero_or_one(p, I_slosh_model, "slosh_model", "spring-mass", "pendulum"));
    if (p->I[I_slosh_enabled]) {
        double total = 0.0;
        if (p->I[I_slosh_model] == 1)
            for (int k = 0; k < p->I[I_n_tanks]; k++)
                CHECK(unit_vector(p, R_d_slosh0_C + 3 * k, 3, k ? "d_slosh0_C[4..6]" : "d_slosh0_C[1..3]"));
        for (int k = 0; k < p->I[I_n_tanks]; k++) {   /* tank k + 1 */
            const param_rule tank[] = {{POSITIVE, R_m_slosh, 2, k, 1, "m_slosh"}, {POSITIVE, R_f_slosh, 2, k, 1, "f_slosh"},
                                       {NON_NEGATIVE, R_zeta_slosh, 2, k, 1, "zeta_slosh"}};
            CHECK_ALL(tank);
            total += R[R_m_slosh + k];
        }
        if (!(total < R[R_m_C])) {
            plant_error(p, "slosh masses (%g kg) must be smaller than m_C (%g kg)", total, R[R_m_C]);
            return -1;
        }
    }
    CHECK_ALL(TARGET_MASSES);
    if (!(R[R_m_T] - 2.0 * R[R_m_panel] > 0.0)) {
        plant_error(p, "m_T (%g kg) must exceed the two panels 2*m_panel (%g kg)", R[R_m_T], 2.0 * R[R_m_panel]);
        return -1;
    }
    CHECK_ALL(TARGET_ENVIRONMENT);
    CHECK(zero_or_one(p, I_integrator, "integrator", "RK4", "Bogacki-Shampine"));
    CHECK_ALL(INITIAL_ATTITUDES);
    return 0;
}
