/* Reference orbit and environment. The reference point starts on the circular
 * orbit of units/common/frames.py and then falls freely in the full field
 * (central + J2): its position is the Kepler circle R_K(t) plus a deviation d(t)
 * integrated with the plant's state (so it stays exact to round-off at metres
 * from 7.6e6 m, and is exactly zero when J2 is off). Frame O = LVLH of the
 * reference point's actual position and velocity; frame N = inertial axes
 * translating with it. Exact differential central gravity, differential J2,
 * gravity-gradient torque, solar radiation pressure and drag. */
#ifndef PLANT_ENVIRONMENT_H
#define PLANT_ENVIRONMENT_H

typedef struct {
    double mu, R_E, J2, radius, inc, raan, u0, n;  /* n: mean motion, rad/s */
    int gravity, j2, gg, srp, drag, third_body, sun_ephemeris;
    double epoch_jd;                  /* TT Julian date of t = 0 */
    double mu_sun, mu_moon;
    double r_sun_I[3], r_moon_I[3];   /* geocentric, m; set by env_ephemeris once per step */
    double sun_I[3], P_srp, C_r;     /* sun_I: unit vector to the Sun for SRP and shadow */
    double sun_dir_I[3];              /* the fixed one (sun_ephemeris off) */
    double rho_ref, h_ref, H_scale, C_d, w_E;
} env_params;

typedef struct {
    double R0_I[3], V0_I[3];  /* reference point in I */
    double A0_I[3];           /* its acceleration (full field), in I */
    double RK_I[3];           /* the Kepler-circle point R_K(t) the deviation is taken from */
    double R_I_O[9];          /* O axes in I (columns) */
    double w_OI_O[3];         /* rate of O w.r.t. I, in O */
    double J2_R0[3];          /* J2 acceleration at R0 (the part every body's differential J2 subtracts) */
    double tb_dir[2][3], tb_k[2];  /* Sun, Moon as seen from R0: unit direction, mu / d^3 */
} orbit_frame;

/* low-precision analytic Sun and Moon (Montenbruck & Gill, Satellite Orbits,
 * 2000, §3.3.2), mean equator and equinox of J2000, at t s after the epoch;
 * and the Sun direction of SRP and shadow (sun_I) */
void env_ephemeris(env_params *e, double t);

/* number of reference-orbit state variables: deviation d_I (m) and its rate (m/s) */
#define ENV_NX 6
/* reference point at time t from the deviation state xo = [d_I, dd_I] from the
 * Kepler circle; with gravity off the point moves uniformly and O keeps its
 * t = 0 axes (free space). */
void env_orbit_frame(const env_params *e, double t, const double *xo, orbit_frame *of);
/* time derivative of the deviation state */
void env_orbit_derivative(const env_params *e, const orbit_frame *of, const double *xo, double *xodot);
/* gravitational acceleration applied in N at a point r_N (m) relative to the
 * reference point: central difference g(R0 + r) - g(R0) (+ differential J2) */
void env_gravity_N(const env_params *e, const orbit_frame *of, const double *r_N, double *g_N);
/* gravity-gradient torque (N.m) about the CoM of a body, in body axes */
void env_gg_torque(const env_params *e, const orbit_frame *of, const double *r_com_N,
                   const double *R_N_B, const double *Ic_B, double *tau_B);
/* SRP (zero in the cylindrical Earth shadow) + drag force (N, in N axes) on a box of edges dims with attitude R_N_B,
 * centre at r_N, inertial-minus-reference velocity v_N */
void env_surface_force_N(const env_params *e, const orbit_frame *of, const double *r_N,
                         const double *v_N, const double *R_N_B, const double *dims, double *F_N);

#endif
