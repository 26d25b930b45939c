#include "environment.h"
#include "linalg.h"

/* the circular Kepler orbit of units/common/frames.py: position and velocity in I
 * at argument of latitude u */
static void kepler_point(const env_params *e, double u, double *R, double *V) {
    const double cO = cos(e->raan), sO = sin(e->raan), ci = cos(e->inc), si = sin(e->inc);
    const double cu = cos(u), su = sin(u);
    const double radial[3] = {cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si};
    const double along[3] = {-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si};
    const double vcirc = e->radius * e->n;
    for (int i = 0; i < 3; i++) {
        R[i] = e->radius * radial[i];
        V[i] = vcirc * along[i];
    }
}

static void j2_accel(const env_params *e, const double *r, double *a) {
    const double r2 = v3_dot(r, r), rn = sqrt(r2);
    const double zr2 = r[2] * r[2] / r2;
    const double k = -1.5 * e->J2 * e->mu * e->R_E * e->R_E / (r2 * r2 * rn);
    a[0] = k * r[0] * (1.0 - 5.0 * zr2);
    a[1] = k * r[1] * (1.0 - 5.0 * zr2);
    a[2] = k * r[2] * (3.0 - 5.0 * zr2);
}

void env_ephemeris(env_params *e, double t) {
    const double d2r = M_PI / 180.0, as2r = d2r / 3600.0;
    const double T = (e->epoch_jd + t / 86400.0 - 2451545.0) / 36525.0;  /* Julian centuries TT */
    const double eps = 23.43929111 * d2r;  /* obliquity of the ecliptic, J2000 */
    const double ce = cos(eps), se = sin(eps);
    /* Sun: mean anomaly, ecliptic longitude (equinox J2000), distance (eq. 3.43) */
    const double M = fmod(357.5256 + 35999.049 * T, 360.0) * d2r;
    const double lam_s = (282.9400 * d2r) + M + (6892.0 * sin(M) + 72.0 * sin(2.0 * M)) * as2r;
    const double r_s = (149.619 - 2.499 * cos(M) - 0.021 * cos(2.0 * M)) * 1e9;
    e->r_sun_I[0] = r_s * cos(lam_s);
    e->r_sun_I[1] = r_s * sin(lam_s) * ce;
    e->r_sun_I[2] = r_s * sin(lam_s) * se;
    /* SRP and the shadow: the geocentric direction (the parallax of the
     * spacecraft's offset from the Earth, < 3e-4 rad at GEO, is left out) */
    if (e->sun_ephemeris) v3_scale(e->sun_I, e->r_sun_I, 1.0 / v3_norm(e->r_sun_I));
    else v3_copy(e->sun_I, e->sun_dir_I);
    /* Moon: mean arguments (deg; L0 with the precession term that refers it to
     * the J2000 equinox), then the series of eqs. 3.47-3.48 */
    const double L0 = fmod(218.31617 + 481267.88088 * T - 1.3972 * T, 360.0) * d2r;
    const double l = fmod(134.96292 + 477198.86753 * T, 360.0) * d2r;
    const double lp = fmod(357.52543 + 35999.04944 * T, 360.0) * d2r;
    const double F = fmod(93.27283 + 483202.01873 * T, 360.0) * d2r;
    const double D = fmod(297.85027 + 445267.11135 * T, 360.0) * d2r;
    const double lam = L0 + as2r * (22640.0 * sin(l) + 769.0 * sin(2 * l) - 4586.0 * sin(l - 2 * D) +
        2370.0 * sin(2 * D) - 668.0 * sin(lp) - 412.0 * sin(2 * F) - 212.0 * sin(2 * l - 2 * D) -
        206.0 * sin(l + lp - 2 * D) + 192.0 * sin(l + 2 * D) - 165.0 * sin(lp - 2 * D) +
        148.0 * sin(l - lp) - 125.0 * sin(D) - 110.0 * sin(l + lp) - 55.0 * sin(2 * F - 2 * D));
    const double beta = as2r * (18520.0 * sin(F + lam - L0 + as2r * (412.0 * sin(2 * F) + 541.0 * sin(lp))) -
        526.0 * sin(F - 2 * D) + 44.0 * sin(l + F - 2 * D) - 31.0 * sin(-l + F - 2 * D) -
        25.0 * sin(-2 * l + F) - 23.0 * sin(lp + F - 2 * D) + 21.0 * sin(-l + F) + 11.0 * sin(-lp + F - 2 * D));
    const double r_m = (385000.0 - 20905.0 * cos(l) - 3699.0 * cos(2 * D - l) - 2956.0 * cos(2 * D) -
        570.0 * cos(2 * l) + 246.0 * cos(2 * l - 2 * D) - 205.0 * cos(lp - 2 * D) - 171.0 * cos(l + 2 * D) -
        152.0 * cos(l + lp - 2 * D)) * 1e3;
    const double xe = r_m * cos(beta) * cos(lam), ye = r_m * cos(beta) * sin(lam), ze = r_m * sin(beta);
    e->r_moon_I[0] = xe;
    e->r_moon_I[1] = ce * ye - se * ze;
    e->r_moon_I[2] = se * ye + ce * ze;
}

/* third-body acceleration of the Sun and Moon at r (geocentric, in I), with the
 * indirect term (the Earth, origin of I, falls toward them too) */
static void third_body_accel(const env_params *e, const double *r, double *a) {
    v3_set(a, 0.0, 0.0, 0.0);
    const double *rb[2] = {e->r_sun_I, e->r_moon_I};
    const double mu[2] = {e->mu_sun, e->mu_moon};
    for (int k = 0; k < 2; k++) {
        double d[3];
        v3_sub(d, rb[k], r);
        const double dn = v3_norm(d), bn = v3_norm(rb[k]);
        for (int i = 0; i < 3; i++) a[i] += mu[k] * (d[i] / (dn * dn * dn) - rb[k][i] / (bn * bn * bn));
    }
}

/* central gravity at R0 + r minus that at R0, as -mu/R0^3 [r - f (R0 + r)],
 * f = 1 - (R0/|R0 + r|)^3, with f from a series or log1p/expm1 so the tiny
 * difference of two large accelerations keeps full precision */
static void central_difference(double mu, const double *R0, const double *r, double *g) {
    const double R0sq = v3_dot(R0, R0), R0n = sqrt(R0sq);
    const double eps = (2.0 * v3_dot(R0, r) + v3_dot(r, r)) / R0sq;
    double f;
    if (fabs(eps) < 1e-3) {
        /* binomial series of 1 - (1 + eps)^(-3/2); the first omitted term,
         * 3003/1024 eps^6, is below 1e-15 of f here */
        f = eps * (1.5 + eps * (-1.875 + eps * (2.1875 + eps * (-2.4609375 + eps * 2.70703125))));
    } else {
        f = -expm1(-1.5 * log1p(eps));
    }
    const double k = -mu / (R0sq * R0n);
    for (int i = 0; i < 3; i++) g[i] = k * (r[i] - f * (R0[i] + r[i]));
}

void env_orbit_frame(const env_params *e, double t, const double *xo, orbit_frame *of) {
    if (!e->gravity) {
        /* free space: uniform motion from the t = 0 state, O keeps its t = 0 axes */
        double R[3], V[3];
        kepler_point(e, e->u0, R, V);
        const double cO = cos(e->raan), sO = sin(e->raan), ci = cos(e->inc), si = sin(e->inc);
        const double cu = cos(e->u0), su = sin(e->u0);
        const double radial[3] = {cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si};
        const double along[3] = {-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si};
        const double normal[3] = {sO * si, -cO * si, ci};
        for (int i = 0; i < 3; i++) {
            of->R_I_O[3 * i + 0] = along[i];
            of->R_I_O[3 * i + 1] = -normal[i];
            of->R_I_O[3 * i + 2] = -radial[i];
            of->RK_I[i] = R[i] + V[i] * t;
            of->R0_I[i] = of->RK_I[i] + xo[i];
            of->V0_I[i] = V[i] + xo[3 + i];
            of->A0_I[i] = 0.0;
        }
        v3_set(of->w_OI_O, 0.0, 0.0, 0.0);
        return;
    }
    double VK[3];
    kepler_point(e, e->u0 + e->n * t, of->RK_I, VK);
    for (int i = 0; i < 3; i++) {
        of->R0_I[i] = of->RK_I[i] + xo[i];
        of->V0_I[i] = VK[i] + xo[3 + i];
    }
    /* the reference point's acceleration in the full field */
    const double *R0 = of->R0_I, *V0 = of->V0_I;
    const double r = v3_norm(R0);
    v3_scale(of->A0_I, R0, -e->mu / (r * r * r));
    v3_set(of->J2_R0, 0.0, 0.0, 0.0);
    if (e->j2) {
        j2_accel(e, R0, of->J2_R0);
        v3_add(of->A0_I, of->A0_I, of->J2_R0);
    }
    if (e->third_body) {
        double a[3];
        third_body_accel(e, R0, a);
        v3_add(of->A0_I, of->A0_I, a);
        const double *rb[2] = {e->r_sun_I, e->r_moon_I};
        const double mu[2] = {e->mu_sun, e->mu_moon};
        for (int k = 0; k < 2; k++) {
            double d[3];
            v3_sub(d, rb[k], R0);
            const double dn = v3_norm(d);
            v3_scale(of->tb_dir[k], d, 1.0 / dn);
            of->tb_k[k] = mu[k] / (dn * dn * dn);
        }
    }
    /* LVLH of the actual position and velocity: x_O along-track, y_O = -orbit
     * normal, z_O = nadir */
    double h[3], radial[3], normal[3], along[3];
    v3_cross(h, R0, V0);
    const double hn = v3_norm(h);
    v3_scale(radial, R0, 1.0 / r);
    v3_scale(normal, h, 1.0 / hn);
    v3_cross(along, normal, radial);
    for (int i = 0; i < 3; i++) {
        of->R_I_O[3 * i + 0] = along[i];
        of->R_I_O[3 * i + 1] = -normal[i];
        of->R_I_O[3 * i + 2] = -radial[i];
    }
    /* rate of the LVLH axes: h/r^2 about the orbit normal, and r a_n / h about
     * the radial direction from the acceleration normal to the orbit plane
     * (which turns the plane; zero for central gravity); Schaub & Junkins,
     * Analytical Mechanics of Space Systems, the Hill-frame rate */
    const double a_n = v3_dot(of->A0_I, normal);
    v3_set(of->w_OI_O, 0.0, -hn / (r * r), -r * a_n / hn);
}

void env_orbit_derivative(const env_params *e, const orbit_frame *of, const double *xo, double *xodot) {
    for (int i = 0; i < 3; i++) xodot[i] = xo[3 + i];
    v3_set(xodot + 3, 0.0, 0.0, 0.0);
    if (!e->gravity) return;
    /* d'' = g(R_K + d) - g_central(R_K): the Kepler circle itself falls with
     * exactly -mu R_K / |R_K|^3 */
    central_difference(e->mu, of->RK_I, xo, xodot + 3);
    if (e->j2) {
        double a[3];
        j2_accel(e, of->R0_I, a);
        v3_add(xodot + 3, xodot + 3, a);
    }
    if (e->third_body) {
        double a[3];
        third_body_accel(e, of->R0_I, a);
        v3_add(xodot + 3, xodot + 3, a);
    }
}

void env_gravity_N(const env_params *e, const orbit_frame *of, const double *r_N, double *g_N) {
    v3_set(g_N, 0.0, 0.0, 0.0);
    if (!e->gravity) return;
    /* N falls with the reference point: each body gets g(R0 + r) - g(R0) */
    central_difference(e->mu, of->R0_I, r_N, g_N);
    if (e->j2) {
        double rd[3], a1[3];
        v3_add(rd, of->R0_I, r_N);
        j2_accel(e, rd, a1);
        for (int i = 0; i < 3; i++) g_N[i] += a1[i] - of->J2_R0[i];
    }
    if (e->third_body) {
        /* the tidal term mu/d^3 [3 (u.r) u - r] of each body seen from R0: the
         * neglected next order is |r|/d of it (< 1e-7 within 20 km of the Moon's
         * 3.6e8 m), and it costs two dot products per body */
        for (int k = 0; k < 2; k++) {
            const double ur = v3_dot(of->tb_dir[k], r_N);
            for (int i = 0; i < 3; i++) g_N[i] += of->tb_k[k] * (3.0 * ur * of->tb_dir[k][i] - r_N[i]);
        }
    }
}

void env_gg_torque(const env_params *e, const orbit_frame *of, const double *r_com_N,
                   const double *R_N_B, const double *Ic_B, double *tau_B) {
    v3_set(tau_B, 0.0, 0.0, 0.0);
    if (!e->gravity || !e->gg) return;
    double rI[3], rB[3], Ir[3];
    v3_add(rI, of->R0_I, r_com_N);
    m3t_mul_v(rB, R_N_B, rI);
    const double rn = v3_norm(rB);
    m3_mul_v(Ir, Ic_B, rB);
    v3_cross(tau_B, rB, Ir);
    v3_scale(tau_B, tau_B, 3.0 * e->mu / (rn * rn * rn * rn * rn));
}

/* projected area of a box seen along the unit direction d_B (body axes) */
static double box_area(const double *dims, const double *d_B) {
    return dims[1] * dims[2] * fabs(d_B[0]) + dims[0] * dims[2] * fabs(d_B[1]) +
           dims[0] * dims[1] * fabs(d_B[2]);
}

/* cylindrical Earth shadow: behind the Earth and within R_E of the Sun line */
static int in_shadow(const env_params *e, const orbit_frame *of, const double *r_N) {
    double rI[3], perp[3];
    v3_add(rI, of->R0_I, r_N);
    const double along = v3_dot(rI, e->sun_I);
    if (along >= 0.0) return 0;
    v3_copy(perp, rI);
    v3_axpy(perp, -along, e->sun_I);
    return v3_norm(perp) < e->R_E;
}

void env_surface_force_N(const env_params *e, const orbit_frame *of, const double *r_N,
                         const double *v_N, const double *R_N_B, const double *dims, double *F_N) {
    v3_set(F_N, 0.0, 0.0, 0.0);
    if (e->srp && !in_shadow(e, of, r_N)) {
        double s_B[3];
        m3t_mul_v(s_B, R_N_B, e->sun_I);
        /* cannonball on the box's projected area, force away from the Sun */
        v3_axpy(F_N, -e->P_srp * e->C_r * box_area(dims, s_B), e->sun_I);
    }
    if (e->drag) {
        double rI[3], vI[3], vrel[3], wxr[3], d_B[3];
        const double wE[3] = {0.0, 0.0, e->w_E};
        v3_add(rI, of->R0_I, r_N);
        v3_add(vI, of->V0_I, v_N);
        v3_cross(wxr, wE, rI);
        v3_sub(vrel, vI, wxr);  /* relative to the co-rotating atmosphere */
        const double vn = v3_norm(vrel);
        if (vn > 0.0) {
            const double h = v3_norm(rI) - e->R_E;
            const double rho = e->rho_ref * exp(-(h - e->h_ref) / e->H_scale);
            double d_N[3];
            v3_scale(d_N, vrel, 1.0 / vn);
            m3t_mul_v(d_B, R_N_B, d_N);
            v3_axpy(F_N, -0.5 * rho * e->C_d * box_area(dims, d_B) * vn * vn, d_N);
        }
    }
}
