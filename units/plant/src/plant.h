/* The proxops plant model, independent of FMI: parameters and I/O live in the
 * arrays R[] and I[] laid out by the generated variables.h; the simulation state
 * is plain data so an FMU state is a struct copy. */
#ifndef PLANT_PLANT_H
#define PLANT_PLANT_H

#include "variables.h"
#include "multibody.h"
#include "environment.h"

#define DRIVE_NX 14                 /* harmonic drives: rotor angle and rate per joint */
#define PLANT_MAX_X (MB_MAXQ + MB_MAXV + 1 + ENV_NX + DRIVE_NX)
#define PLANT_MSG 512
#define G0_SLOSH 9.80665            /* m/s2: f_slosh is the pendulum frequency at 1 g */
#define PENDULUM_BOB_INERTIA 1e-4   /* bob inertia / (m L^2), see build_slosh */

enum { CAPTURE_OPEN = 0, CAPTURE_DONE = 1, CAPTURE_REFUSED_DISTANCE = 2, CAPTURE_REFUSED_VELOCITY = 3 };

typedef struct {
    /* body indices in the tree (-1 when absent) */
    int bus, link[7], slosh[2], array[2], target, panel[2];
    double l_ee;            /* E offset along z of body 7 */
    double slosh_L[2];      /* pendulum lengths g0 / (2 pi f_slosh)^2 */
    double r_Fcom_C[3];     /* point where F_C acts and tau_C is taken about: the nominal bus CoM r_Cnom_C */
    double q_O_T_ref[4];    /* target attitude hold reference */
    double hold_kp[3], hold_kd[3];
    env_params env;
} plant_consts;

typedef struct {
    double R[N_REAL];
    int I[N_INT];
    /* simulation state (everything below is restored by set-state) */
    double time;
    int ready;              /* initialisation done, model built */
    int captured, status;
    double r_T_7[3], R_7_T[9];  /* target pose in body 7, fixed at capture */
    double a_slosh[2];      /* specific force at each pendulum hinge at the step start, m/s2 */
    int nx;
    double x[PLANT_MAX_X];  /* [q (nq), v (nv), W_joint, reference-orbit deviation (ENV_NX), drives (0 or DRIVE_NX)] */
    mb_model mb;
    plant_consts k;
    char msg[PLANT_MSG];    /* last error / info message */
} plant_t;

/* auxiliary results of one derivative evaluation (for outputs) */
typedef struct {
    mb_kin kin;
    orbit_frame of;
} plant_aux;

/* index in x of the reference-orbit state (after q, v and W_joint) */
static inline int plant_ix_orbit(const plant_t *p) { return p->mb.nq + p->mb.nv + 1; }
/* index in x of the drive states (after the reference orbit's) */
static inline int plant_ix_drive(const plant_t *p) { return plant_ix_orbit(p) + ENV_NX; }

void plant_defaults(plant_t *p);
/* validate parameters, build the model, set the initial state, compute outputs;
 * returns 0, or -1 with p->msg set */
int plant_initialize(plant_t *p, double t0);
/* advance from p->time by h (any h > 0), landing exactly; returns 0 or -1 */
int plant_step(plant_t *p, double h);

/* --- internal, one concern per file --- */
int plant_validate(plant_t *p);                                   /* params.c */
int plant_build_tree(plant_t *p, int stacked);                    /* model_build.c */
void plant_initial_state(plant_t *p);                             /* model_build.c */
int plant_derivatives(plant_t *p, double t, const double *x, double *xdot, plant_aux *aux); /* dynamics.c */
int plant_integrate(plant_t *p, double h);                        /* integrator.c */
int plant_outputs(plant_t *p);                                    /* outputs.c */
/* pendulum damping from the specific force at each hinge now (once per step) */
int plant_slosh_update(plant_t *p);                               /* dynamics.c */
/* acceleration minus gravity of point r_B of body i, in body axes (after a derivative) */
void plant_specific_force(const plant_t *p, const plant_aux *aux, int i, const double *r_B, double *f_B); /* dynamics.c */
/* harmonic drives (drives.c): number of states (0 with ideal joints), joint forces
 * on the links and the drive derivatives (returns the motors' power), initial
 * state, outputs (returns the drives' stored energy) */
int plant_drive_nx(const plant_t *p);
double plant_drive_forces(const plant_t *p, const double *q_link, const double *qd_link,
                          const double *xd, double *tau_link, double *xd_dot);
void plant_drive_initial(plant_t *p, int ix);
void plant_drive_gyro(const plant_t *p, const mb_kin *kin, const double *xd, const double *xd_dot,
                      double (*f)[6]);
void plant_drive_momentum(const plant_t *p, const mb_kin *kin, double *L_N);
double plant_drive_outputs(plant_t *p, const double *q_link, const double *qd_link);
/* joint j's gear spring torque at deflection d (rotor minus link, joint side);
 * energy (may be NULL): the energy it stores there */
double plant_gear_spring(const plant_t *p, int j, double d, double *energy);
/* refuse gears too stiff for the sub-step h_int (w_max: the highest gear mode, rad/s) */
int plant_drive_check(plant_t *p, double *w_max);
int plant_try_capture(plant_t *p);                               /* capture.c */
/* chaser-target clearance (pair, may be NULL: the two body indices) and the
 * arm's self clearance (may be NULL) */
double plant_clearance(const plant_t *p, const mb_kin *kin, int *pair, double *self_clearance); /* contact.c */
void plant_error(plant_t *p, const char *fmt, ...);

#endif
