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

static int positive(plant_t *p, int idx, int n, const char *name) {
    for (int i = 0; i < n; i++)
        if (!(p->R[idx + i] > 0.0)) {
            char buf[64];
            plant_error(p, "parameter %s must be > 0 (got %g)", scalar_name(buf, sizeof buf, name, n, i), p->R[idx + i]);
            return -1;
        }
    return 0;
}

static int non_negative(plant_t *p, int idx, int n, const char *name) {
    for (int i = 0; i < n; i++)
        if (!(p->R[idx + i] >= 0.0)) {
            char buf[64];
            plant_error(p, "parameter %s must be >= 0 (got %g)", scalar_name(buf, sizeof buf, name, n, i), p->R[idx + i]);
            return -1;
        }
    return 0;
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

#define CHECK(expr) do { if ((expr) != 0) return -1; } while (0)

static int valid_drives(plant_t *p) {
    if (p->I[I_drive_model] != 0 && p->I[I_drive_model] != 1) {
        plant_error(p, "parameter drive_model must be 0 (ideal joints) or 1 (harmonic drives), got %d", p->I[I_drive_model]);
        return -1;
    }
    if (p->I[I_drive_model] == 0) return 0;
    CHECK(positive(p, R_gear_ratio, 7, "gear_ratio"));
    CHECK(positive(p, R_J_motor, 7, "J_motor"));
    CHECK(positive(p, R_k_gear, 7, "k_gear"));
    CHECK(non_negative(p, R_c_gear, 7, "c_gear"));
    CHECK(non_negative(p, R_tau_coulomb, 7, "tau_coulomb"));
    CHECK(non_negative(p, R_tau_breakaway, 7, "tau_breakaway"));
    CHECK(positive(p, R_v_stribeck, 7, "v_stribeck"));
    CHECK(non_negative(p, R_b_visc, 7, "b_visc"));
    CHECK(positive(p, R_v_fric_eps, 1, "v_fric_eps"));
    return 0;
}

int plant_validate(plant_t *p) {
    double *R = p->R;
    CHECK(all_finite(p));
    CHECK(positive(p, R_m_C, 1, "m_C"));
    CHECK(spd_inertia(p, R_I_C_C, "I_C_C"));
    CHECK(positive(p, R_bus_dim_C, 3, "bus_dim_C"));
    CHECK(non_negative(p, R_array_dim_C, 3, "array_dim_C"));
    CHECK(non_negative(p, R_m_array, 1, "m_array"));
    CHECK(positive(p, R_f_array, 1, "f_array"));
    CHECK(non_negative(p, R_zeta_array, 1, "zeta_array"));
    CHECK(non_negative(p, R_l_arm, 5, "l_arm"));
    CHECK(positive(p, R_l_arm + 1, 2, "l_arm (l1, l2)"));
    CHECK(positive(p, R_m_link, 7, "m_link"));
    CHECK(positive(p, R_r_link, 1, "r_link"));
    CHECK(unit_vector(p, R_q_C_A0, 4, "q_C_A0"));
    CHECK(valid_drives(p));
    if (p->I[I_n_tanks] < 0 || p->I[I_n_tanks] > 2) {
        plant_error(p, "parameter n_tanks must be 0, 1 or 2 (got %d)", p->I[I_n_tanks]);
        return -1;
    }
    if (p->I[I_slosh_model] != 0 && p->I[I_slosh_model] != 1) {
        plant_error(p, "parameter slosh_model must be 0 (spring-mass) or 1 (pendulum), got %d", p->I[I_slosh_model]);
        return -1;
    }
    if (p->I[I_slosh_enabled]) {
        double total = 0.0;
        if (p->I[I_slosh_model] == 1)
            for (int k = 0; k < p->I[I_n_tanks]; k++)
                CHECK(unit_vector(p, R_d_slosh0_C + 3 * k, 3, k ? "d_slosh0_C[4..6]" : "d_slosh0_C[1..3]"));
        for (int k = 0; k < p->I[I_n_tanks]; k++) {
            CHECK(positive(p, R_m_slosh + k, 1, k ? "m_slosh[2]" : "m_slosh[1]"));
            CHECK(positive(p, R_f_slosh + k, 1, k ? "f_slosh[2]" : "f_slosh[1]"));
            CHECK(non_negative(p, R_zeta_slosh + k, 1, k ? "zeta_slosh[2]" : "zeta_slosh[1]"));
            total += R[R_m_slosh + k];
        }
        if (!(total < R[R_m_C])) {
            plant_error(p, "slosh masses (%g kg) must be smaller than m_C (%g kg)", total, R[R_m_C]);
            return -1;
        }
    }
    CHECK(positive(p, R_m_T, 1, "m_T"));
    CHECK(non_negative(p, R_m_panel, 1, "m_panel"));
    if (!(R[R_m_T] - 2.0 * R[R_m_panel] > 0.0)) {
        plant_error(p, "m_T (%g kg) must exceed the two panels 2*m_panel (%g kg)", R[R_m_T], 2.0 * R[R_m_panel]);
        return -1;
    }
    CHECK(spd_inertia(p, R_I_Tbus_T, "I_Tbus_T"));
    CHECK(positive(p, R_bus_dim_T, 3, "bus_dim_T"));
    CHECK(non_negative(p, R_panel_dim, 3, "panel_dim"));
    CHECK(non_negative(p, R_l_beam, 1, "l_beam"));
    CHECK(positive(p, R_f_flex, 1, "f_flex"));
    CHECK(non_negative(p, R_zeta_flex, 1, "zeta_flex"));
    CHECK(unit_vector(p, R_q_T_G, 4, "q_T_G"));
    CHECK(positive(p, R_hold_wn, 1, "hold_wn"));
    CHECK(non_negative(p, R_hold_zeta, 1, "hold_zeta"));
    CHECK(positive(p, R_orbit_alt, 1, "orbit_alt"));
    CHECK(non_negative(p, R_mu_sun, 1, "mu_sun"));
    CHECK(non_negative(p, R_mu_moon, 1, "mu_moon"));
    CHECK(positive(p, R_mu_E, 1, "mu_E"));
    CHECK(positive(p, R_R_E, 1, "R_E"));
    CHECK(unit_vector(p, R_sun_dir_I, 3, "sun_dir_I"));
    CHECK(non_negative(p, R_P_srp, 1, "P_srp"));
    CHECK(non_negative(p, R_C_r, 1, "C_r"));
    CHECK(non_negative(p, R_rho_ref, 1, "rho_ref"));
    CHECK(positive(p, R_H_scale, 1, "H_scale"));
    CHECK(non_negative(p, R_C_d, 1, "C_d"));
    CHECK(positive(p, R_cap_pos_tol, 1, "cap_pos_tol"));
    CHECK(positive(p, R_cap_vel_tol, 1, "cap_vel_tol"));
    CHECK(non_negative(p, R_contact_margin, 1, "contact_margin"));
    CHECK(positive(p, R_h_int, 1, "h_int"));
    if (p->I[I_integrator] != 0 && p->I[I_integrator] != 1) {
        plant_error(p, "parameter integrator must be 0 (RK4) or 1 (Bogacki-Shampine), got %d", p->I[I_integrator]);
        return -1;
    }
    CHECK(unit_vector(p, R_q_O_C0, 4, "q_O_C0"));
    CHECK(unit_vector(p, R_q_O_T0, 4, "q_O_T0"));
    return 0;
}
