/* Contact detection: minimum clearance between simplified shapes -- boxes for
 * the buses, chaser wings and target panels, capsules for the arm links.
 * Two minima: chaser (bus, wings, arm) vs target (bus, panels), and the
 * chaser's own arm vs its bus/wings (not link 1, which sits on it) and vs
 * non-adjacent links. After capture link 7 vs the target is excluded (it
 * holds it). Penetration depth is not computed:
 * overlapping shapes give clearance 0. Written by hand: no dependency allowed. */
#include <stdlib.h>
#include "plant.h"

#define MAX_SHAPES 16

typedef struct {
    int is_box, body, link;       /* link: arm index 0..6 or -1 */
    int side;                     /* 0 chaser, 1 target */
    double c[3], R[9], h[3];      /* box: centre, axes (columns), half edges */
    double a[3], b[3], radius;    /* capsule segment and radius */
    double bound;                 /* bounding-sphere radius about c */
} shape;

static double point_box_sq(const shape *s, const double *pt) {
    double d[3], l[3], acc = 0.0;
    v3_sub(d, pt, s->c);
    m3t_mul_v(l, s->R, d);
    for (int i = 0; i < 3; i++) {
        double e = fabs(l[i]) - s->h[i];
        if (e > 0.0) acc += e * e;
    }
    return acc;
}

/* distance from a segment to a box: convex in the segment parameter, so a
 * golden-section search converges to the minimum */
static double segment_box(const double *a, const double *b, const shape *s) {
    const double g = 0.5 * (sqrt(5.0) - 1.0);
    double lo = 0.0, hi = 1.0, pt[3], d[3];
    v3_sub(d, b, a);
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1, f2;
    for (int i = 0; i < 3; i++) pt[i] = a[i] + x1 * d[i];
    f1 = point_box_sq(s, pt);
    for (int i = 0; i < 3; i++) pt[i] = a[i] + x2 * d[i];
    f2 = point_box_sq(s, pt);
    for (int it = 0; it < 50 && (f1 > 0.0 || f2 > 0.0); it++) {
        if (f1 < f2) { hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo);
            for (int i = 0; i < 3; i++) pt[i] = a[i] + x1 * d[i];
            f1 = point_box_sq(s, pt);
        } else { lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo);
            for (int i = 0; i < 3; i++) pt[i] = a[i] + x2 * d[i];
            f2 = point_box_sq(s, pt);
        }
    }
    double best = f1 < f2 ? f1 : f2;
    double fa = point_box_sq(s, a), fb = point_box_sq(s, b);
    if (fa < best) best = fa;
    if (fb < best) best = fb;
    return sqrt(best);
}

/* segment-segment distance (Ericson, Real-Time Collision Detection, 5.1.9) */
static double segment_segment(const double *p1, const double *q1, const double *p2, const double *q2) {
    double d1[3], d2[3], r[3];
    v3_sub(d1, q1, p1); v3_sub(d2, q2, p2); v3_sub(r, p1, p2);
    const double a = v3_dot(d1, d1), e = v3_dot(d2, d2), f = v3_dot(d2, r);
    double s, t;
    if (a <= 1e-18 && e <= 1e-18) { s = t = 0.0; }
    else if (a <= 1e-18) { s = 0.0; t = fmin(fmax(f / e, 0.0), 1.0); }
    else {
        const double c = v3_dot(d1, r);
        if (e <= 1e-18) { t = 0.0; s = fmin(fmax(-c / a, 0.0), 1.0); }
        else {
            const double b = v3_dot(d1, d2), den = a * e - b * b;
            s = den > 0.0 ? fmin(fmax((b * f - c * e) / den, 0.0), 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0) { t = 0.0; s = fmin(fmax(-c / a, 0.0), 1.0); }
            else if (t > 1.0) { t = 1.0; s = fmin(fmax((b - c) / a, 0.0), 1.0); }
        }
    }
    double c1[3], c2[3], dd[3];
    for (int i = 0; i < 3; i++) { c1[i] = p1[i] + s * d1[i]; c2[i] = p2[i] + t * d2[i]; }
    v3_sub(dd, c1, c2);
    return v3_norm(dd);
}

static void box_edge(const shape *s, int k, double *a, double *b) {
    /* 12 edges: axis k/4, the other two half-edge signs from k%4 */
    const int ax = k / 4, u = (ax + 1) % 3, w = (ax + 2) % 3;
    const double su = (k & 1) ? 1.0 : -1.0, sw = (k & 2) ? 1.0 : -1.0;
    double la[3], lb[3];
    la[ax] = -s->h[ax]; lb[ax] = s->h[ax];
    la[u] = lb[u] = su * s->h[u];
    la[w] = lb[w] = sw * s->h[w];
    m3_mul_v(a, s->R, la); v3_add(a, a, s->c);
    m3_mul_v(b, s->R, lb); v3_add(b, b, s->c);
}

static double box_box(const shape *A, const shape *B) {
    /* for separated boxes a closest pair always has a point on an edge of one of
     * them, so the minimum over the 24 edges is exact */
    double best = INFINITY, a[3], b[3];
    for (int k = 0; k < 12; k++) {
        box_edge(A, k, a, b);
        double d = segment_box(a, b, B);
        if (d < best) best = d;
        box_edge(B, k, a, b);
        d = segment_box(a, b, A);
        if (d < best) best = d;
        if (best == 0.0) break;
    }
    return best;
}

static double shape_distance(const shape *A, const shape *B) {
    if (A->is_box && B->is_box) return box_box(A, B);
    if (A->is_box) return fmax(segment_box(B->a, B->b, A) - B->radius, 0.0);
    if (B->is_box) return fmax(segment_box(A->a, A->b, B) - A->radius, 0.0);
    return fmax(segment_segment(A->a, A->b, B->a, B->b) - A->radius - B->radius, 0.0);
}

static void add_box(shape *S, int *n, const mb_kin *kin, int body, int side, const double *c_B, const double *dims) {
    if (body < 0 || dims[0] * dims[1] * dims[2] <= 0.0) return;
    shape *s = &S[(*n)++];
    memset(s, 0, sizeof *s);
    s->is_box = 1; s->body = body; s->link = -1; s->side = side;
    mb_point(kin, body, c_B, s->c, NULL);
    memcpy(s->R, kin->R_N_B[body], sizeof s->R);
    v3_scale(s->h, dims, 0.5);
    s->bound = v3_norm(s->h);
}

static void add_capsule(shape *S, int *n, const mb_kin *kin, int body, int link, double length, double radius) {
    if (length <= 0.0) return;
    shape *s = &S[(*n)++];
    memset(s, 0, sizeof *s);
    s->body = body; s->link = link; s->side = 0; s->radius = radius;
    const double z[3] = {0.0, 0.0, length}, o[3] = {0, 0, 0};
    mb_point(kin, body, o, s->a, NULL);
    mb_point(kin, body, z, s->b, NULL);
    for (int i = 0; i < 3; i++) s->c[i] = 0.5 * (s->a[i] + s->b[i]);
    s->bound = 0.5 * length + radius;
}

static int pair_checked(const plant_t *p, const shape *A, const shape *B) {
    if (A->side != B->side) {
        const shape *arm = A->side == 0 ? A : B, *tgt = A->side == 0 ? B : A;
        return !(p->captured && arm->link == 6 && tgt->body == p->k.target);
    }
    if (A->side == 1) return 0;                      /* target with itself */
    if (A->link < 0 && B->link < 0) return 0;        /* bus with its wings */
    if (A->link >= 0 && B->link >= 0) {
        /* capsules exist for links 1, 3, 4, 6, 7; neighbours in that chain touch at a joint */
        static const int chain_pos[7] = {0, -9, 1, 2, -9, 3, 4};
        return abs(chain_pos[A->link] - chain_pos[B->link]) > 1;
    }
    const shape *arm = A->link >= 0 ? A : B;
    return arm->link > 1;                            /* link 1 sits on the bus */
}

double plant_clearance(const plant_t *p, const mb_kin *kin, int *pair, double *self_clearance) {
    const double *R = p->R;
    shape S[MAX_SHAPES];
    int n = 0;
    const double o[3] = {0, 0, 0};
    add_box(S, &n, kin, p->k.bus, 0, o, &R[R_bus_dim_C]);
    for (int s = 0; s < 2; s++) {
        const int w = p->k.array[s];
        if (w >= 0) { add_box(S, &n, kin, w, 0, p->mb.b[w].I.c, &R[R_array_dim_C]); continue; }
        const double c[3] = {0.0, (s ? -0.5 : 0.5) * (R[R_bus_dim_C + 1] + R[R_array_dim_C + 1]), 0.0};
        add_box(S, &n, kin, p->k.bus, 0, c, &R[R_array_dim_C]);
    }
    const double seg[7] = {R[R_l_arm], 0.0, R[R_l_arm + 1], R[R_l_arm + 2], 0.0, R[R_l_arm + 3], R[R_l_arm + 4]};
    for (int j = 0; j < 7; j++) add_capsule(S, &n, kin, p->k.link[j], j, seg[j], R[R_r_link]);
    add_box(S, &n, kin, p->k.target, 1, o, &R[R_bus_dim_T]);
    for (int s = 0; s < 2; s++)
        if (p->k.panel[s] >= 0) add_box(S, &n, kin, p->k.panel[s], 1, p->mb.b[p->k.panel[s]].I.c, &R[R_panel_dim]);
    /* bounding-sphere lower bounds first, exact distances in increasing bound
     * order: most pairs are never evaluated exactly */
    typedef struct { int i, j; double lb; } cand;
    cand c[MAX_SHAPES * MAX_SHAPES / 2];
    int nc = 0;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            if (!pair_checked(p, &S[i], &S[j])) continue;
            double dc[3];
            v3_sub(dc, S[i].c, S[j].c);
            cand x = {i, j, v3_norm(dc) - S[i].bound - S[j].bound};
            int k = nc++;
            while (k > 0 && c[k - 1].lb > x.lb) { c[k] = c[k - 1]; k--; }  /* insertion sort */
            c[k] = x;
        }
    double best[2] = {INFINITY, INFINITY};  /* [chaser-target, chaser self] */
    for (int k = 0; k < nc; k++) {
        const shape *A = &S[c[k].i], *B = &S[c[k].j];
        const int self = A->side == B->side;
        if (c[k].lb >= best[self]) continue;  /* cannot beat it */
        const double d = shape_distance(A, B);
        if (d < best[self]) {
            best[self] = d;
            if (pair && !self) { pair[0] = A->body; pair[1] = B->body; }
        }
    }
    if (self_clearance) *self_clearance = best[1];
    return best[0];
}
