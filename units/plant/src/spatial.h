/* Spatial (6-D) vector algebra after Featherstone, "Rigid Body Dynamics
 * Algorithms" (2008). Spatial vectors are [angular; linear], expressed in a body
 * frame about its origin. A transform X_B_A (A -> B) stores E = R_B_A and r, the
 * position of B's origin in A coordinates. */
#ifndef PLANT_SPATIAL_H
#define PLANT_SPATIAL_H

#include "linalg.h"

typedef struct { double E[9]; double r[3]; } xform;

static inline void xf_identity(xform *X) { m3_identity(X->E); v3_set(X->r, 0, 0, 0); }

/* A motion vector [w; v] and a force vector [f; n] with its halves swapped
 * transform alike (Featherstone 2008, §2.8: X* = X^-T): one half is only
 * rotated (w, f), the other takes the r x term. The two kernels below are
 * written once for both, on the halves a (rotated) and b (with r x a). */
static inline void xf_apply(double *oa, double *ob, const xform *X, const double *a, const double *b) {
    double t[3], ac[3];
    v3_copy(ac, a);
    v3_cross(t, X->r, a);           /* r x a */
    v3_sub(t, b, t);                /* b - r x a */
    m3_mul_v(oa, X->E, ac);
    m3_mul_v(ob, X->E, t);
}
static inline void xf_apply_inv(double *oa, double *ob, const xform *X, const double *a, const double *b) {
    double ra[3], rb[3], t[3];
    m3t_mul_v(ra, X->E, a);
    m3t_mul_v(rb, X->E, b);
    v3_cross(t, X->r, ra);
    v3_copy(oa, ra);
    v3_add(ob, rb, t);              /* E^T b + r x E^T a */
}
/* motion vector m_A -> m_B */
static inline void xf_motion(double *o, const xform *X, const double *m) { xf_apply(o, o + 3, X, m, m + 3); }
/* inverse motion m_B -> m_A */
static inline void xf_motion_inv(double *o, const xform *X, const double *m) { xf_apply_inv(o, o + 3, X, m, m + 3); }
/* force f_A -> f_B */
static inline void xf_force(double *o, const xform *X, const double *f) { xf_apply(o + 3, o, X, f + 3, f); }
/* transpose force f_B -> f_A (X^T f, used to pass forces to the parent) */
static inline void xf_force_inv(double *o, const xform *X, const double *f) { xf_apply_inv(o + 3, o, X, f + 3, f); }
/* composition: (X_C_B * X_B_A) = X_C_A */
static inline void xf_compose(xform *o, const xform *X_C_B, const xform *X_B_A) {
    xform t;
    m3_mul(t.E, X_C_B->E, X_B_A->E);
    double rr[3];
    m3t_mul_v(rr, X_B_A->E, X_C_B->r);
    v3_add(t.r, X_B_A->r, rr);
    *o = t;
}

/* spatial cross products */
static inline void crm(double *o, const double *v, const double *m) {  /* v x m */
    double a[3], b[3], c[3];
    v3_cross(a, v, m);
    v3_cross(b, v, m + 3);
    v3_cross(c, v + 3, m);
    v3_copy(o, a);
    v3_add(o + 3, b, c);
}
static inline void crf(double *o, const double *v, const double *f) {  /* v x* f */
    double a[3], b[3], c[3];
    v3_cross(a, v, f);
    v3_cross(b, v + 3, f + 3);
    v3_cross(c, v, f + 3);
    v3_add(o, a, b);
    v3_copy(o + 3, c);
}

/* rigid-body inertia: mass, CoM c in body frame, Ic about the CoM */
typedef struct { double m; double c[3]; double Ic[9]; } rbi;

/* h = I v (spatial momentum about the body origin) */
static inline void rbi_mul(double *h, const rbi *I, const double *v) {
    double vc[3], t[3], f[3], n[3];
    v3_cross(t, v, I->c);           /* w x c */
    v3_add(vc, v + 3, t);           /* velocity of the CoM */
    v3_scale(f, vc, I->m);
    m3_mul_v(n, I->Ic, v);
    v3_cross(t, I->c, f);
    v3_add(h, n, t);
    v3_copy(h + 3, f);
}
void rbi_to6(double *M, const rbi *I);             /* 6x6 row-major */
/* o = X^T M X for a 6x6 M given in B and X = X_B_A (result in A). `axis`
 * says what E is: -1 general, 3 identity, 0/1/2 the transpose of a rotation
 * about x/y/z by an angle with cosine c and sine s (a revolute joint whose
 * placement has no rotation) -- the cheap cases of the articulated-body pass. */
void m6_congruence(double *o, const xform *X, const double *M, int axis, double c, double s);
static inline void m6_mul_v(double *o, const double *M, const double *v) {
    for (int i = 0; i < 6; i++) {
        double s = 0.0;
        for (int j = 0; j < 6; j++) s += M[6 * i + j] * v[j];
        o[i] = s;
    }
}

#endif
