/* The fast time-optimal solver's backward and forward passes, compiled (planmpc.planning.passes_c).
 *
 * The same discrete problem as the numpy passes of reachability.py: nodes s_0..s_N,
 * b_j = v_j^2, one acceleration a_j = (b_{j+1} - b_j) / (2 ds_j) per interval, admissible at
 * both end nodes on the interval's piece. Backward: x_N = b_end, x_j = min(cap_j, G_j(x_{j+1}));
 * forward: y_0 = b_start, y_{j+1} = min(x_{j+1}, F_j(y_j)). Where numpy solves each pass for all
 * nodes at once (Newton on the recurrence, a prefix scan per iteration), this solves it node by
 * node: the explicit condition first, then the implicit one by a safeguarded Newton iteration
 * from above (its function is convex and increasing, so the iterates stay on the infeasible side
 * and converge quadratically), bisection when a step leaves the bracket.
 *
 * Intervals: the caps and acceleration boxes (per piece, from numpy), the motor current and
 * voltage rows (linear in a at fixed b, with sqrt(b) terms), and the friction circles (linear
 * rows and the margin g = sqrt(P) + sqrt(Q) - |fy|, concave along a, whose zero is bracketed and
 * found by tangent and chord steps). Each constraint is evaluated only on the pieces where the
 * numpy screening says it can bind. Any case this code does not settle (an infeasible pass, a
 * root it cannot bracket, a failed final check) returns a status, and the caller runs the numpy
 * passes, which also word the message.
 */
#include <math.h>
#include <stddef.h>

#define STATUS_OK 0
#define STATUS_BRACKET 1   /* a node's implicit condition could not be bracketed (infeasible or steep) */
#define STATUS_ITER 2      /* a root did not converge */
#define STATUS_CHECK 3     /* the final check of the lower conditions failed */
#define STATUS_NONFINITE 4

#define SIDE_LOWER 0
#define SIDE_UPPER 1
#define SIDE_BOTH 2

/* As in constraints/friction.py and constraints/base.py. */
#define F_MAX_ITER 60
#define F_TOL 1e-11
#define F_G_TOL 1e-12
#define F_FAR 1e3
#define F_STEEP 1e12
#define SQRT_EPS 1e-10
/* The implicit condition's accepted residual (m/s^2 times 2 ds), and the final check (m/s^2). */
#define ROOT_TOL 1e-11
#define ROOT_MAX_ITER 100
#define CHECK_TOL 1e-7

typedef struct {
    int n_pieces;
    const double *box_cap, *box_lo, *box_hi; /* (P,) */
    /* friction, in units of mu m g: (P, 6) row-major, the quantities fx_r, fx_l, fy, mu n_r, mu n_l, n_c */
    const double *z0, *za, *zb, *z0s, *zas;
    const double *lateral, *b_corner, *friction_binds; /* (P,) flags as 0/1 */
    /* motors: (P, 2 limits, 2 wheels, 5): c_up, c_lo, ca, cb, cv; q_max per limit; binds (P, 2) */
    const double *motor, *q_max, *motor_binds;
    /* per piece and side: the last friction end found (b, end, slope), for the next search's guess;
     * then, at last + 6 P, the last interval evaluated (piece, side, b, lo, hi, dlo, dhi): a node's
     * result is where the next node starts, on the same piece inside a piece */
    double *last;
} Model;

typedef struct {
    double lo, hi, dlo, dhi;
} Interval;

static void row(Interval *iv, double c, double ca, double cb) {
    /* intersect with {a : c + ca a <= 0}; the slope follows the bound that becomes active */
    if (ca > 0.0) {
        double r = -c / ca;
        if (r < iv->hi) { iv->hi = r; iv->dhi = -cb / ca; }
    } else if (ca < 0.0) {
        double r = -c / ca;
        if (r > iv->lo) { iv->lo = r; iv->dlo = -cb / ca; }
    } else if (c > 0.0) {
        iv->lo = INFINITY; iv->hi = -INFINITY;
    }
}

/* The friction set's linear rows (|fx_i| <= mu n_i, n_c >= 0) on the line z + dz t: c = z's row,
 * ca = dz's, cb = dzb's (0 when dzb is NULL). */
static void friction_rows(Interval *f, const double *z, const double *dz, const double *dzb) {
    static const double none[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    const double *e = dzb != NULL ? dzb : none;
    row(f, z[0] - z[3], dz[0] - dz[3], e[0] - e[3]);
    row(f, -z[0] - z[3], -dz[0] - dz[3], -e[0] - e[3]);
    row(f, z[1] - z[4], dz[1] - dz[4], e[1] - e[4]);
    row(f, -z[1] - z[4], -dz[1] - dz[4], -e[1] - e[4]);
    row(f, -z[5], -dz[5], -e[5]);
}

static void margin_on_line(const double *c0, const double *c1, double t, double *g, double *s) {
    double f0 = c0[0] + c1[0] * t, f1 = c0[1] + c1[1] * t, f2 = c0[2] + c1[2] * t, f3 = c0[3] + c1[3] * t, f4 = c0[4] + c1[4] * t;
    double pp = f0 * f1, qq = f2 * f3;
    double sp = sqrt(pp > 0.0 ? pp : 0.0), sq = sqrt(qq > 0.0 ? qq : 0.0);
    *g = sp + sq - fabs(f4);
    double tp = sp > 0.0 ? 0.5 * (c1[0] * f1 + c1[1] * f0) / sp : -INFINITY;
    double tq = sq > 0.0 ? 0.5 * (c1[2] * f3 + c1[3] * f2) / sq : -INFINITY;
    double sy = f4 > 0.0 ? 1.0 : (f4 < 0.0 ? -1.0 : 0.0);
    *s = tp + tq - sy * c1[4];
}

/* Largest t in [t_in, t_out] with g >= 0 on the line z + zt t (g concave; t_in admissible by the
 * rows). Returns an admissible t within F_TOL of the end (or t_out where g holds there). */
static double upper_end(const double *z, const double *zt, double t_in, double t_out, double guess, long *evals) {
    double c0[5] = {z[3] - z[0], z[3] + z[0], z[4] - z[1], z[4] + z[1], z[2]};
    double c1[5] = {zt[3] - zt[0], zt[3] + zt[0], zt[4] - zt[1], zt[4] + zt[1], zt[2]};
    double g_out, s_out, g_in, s_in, g, s;
    margin_on_line(c0, c1, t_out, &g_out, &s_out);
    ++*evals;
    if (!(g_out < 0.0)) return t_out;
    margin_on_line(c0, c1, t_in, &g_in, &s_in);
    ++*evals;
    if (guess > t_in && guess < t_out) { /* false for nan: no guess */
        margin_on_line(c0, c1, guess, &g, &s);
        ++*evals;
        if (g >= -F_G_TOL) { t_in = guess; g_in = g; s_in = s; } else { t_out = guess; g_out = g; s_out = s; }
    }
    for (int it = 0; it < F_MAX_ITER; ++it) {
        double tol = F_TOL * (1.0 + fabs(t_in));
        double step_in = -g_in / s_in;
        if (t_out - t_in <= tol || g_in <= F_G_TOL || (s_in < 0.0 && step_in <= tol)) return t_in;
        /* tangents lie above the concave g: their zeros are outer bounds */
        double tn = INFINITY;
        if (s_in < 0.0) tn = t_in + step_in;
        if (s_out < 0.0 && t_out - g_out / s_out < tn) tn = t_out - g_out / s_out;
        if (tn < t_out && tn > t_in) {
            margin_on_line(c0, c1, tn, &g, &s);
            ++*evals;
            if (g >= -F_G_TOL) { t_in = tn; g_in = g; s_in = s; } else { t_out = tn; g_out = g; s_out = s; }
        }
        /* the chord lies below g: its zero is inside */
        double tc = t_in + g_in * (t_out - t_in) / (g_in - g_out);
        if (!isfinite(tc) || tc <= t_in || tc >= t_out) tc = 0.5 * (t_in + t_out);
        margin_on_line(c0, c1, tc, &g, &s);
        ++*evals;
        if (g >= -F_G_TOL) { t_in = tc; g_in = g; s_in = s; } else { t_out = tc; g_out = g; s_out = s; }
    }
    return t_in;
}

static double ratio_or_down(double num, double root) { return root > 0.0 ? num / root : -INFINITY; }

/* d g / d along dz at the quantities z (the implicit slopes of an end) */
static double margin_slope(const double *z, const double *dz) {
    double xr = z[0], xl = z[1], y = z[2], nr = z[3], nl = z[4];
    double pp = nr * nr - xr * xr, qq = nl * nl - xl * xl;
    double sp = sqrt(pp > 0.0 ? pp : 0.0), sq = sqrt(qq > 0.0 ? qq : 0.0);
    double sy = y > 0.0 ? 1.0 : (y < 0.0 ? -1.0 : 0.0);
    return ratio_or_down(nr * dz[3] - xr * dz[0], sp) + ratio_or_down(nl * dz[4] - xl * dz[1], sq) - sy * dz[2];
}

static void friction(const Model *m, int p, double b, int side, Interval *out, long *evals) {
    const double *zbp = m->zb + 6 * p;
    const double *zap = b <= 0.0 ? m->zas + 6 * p : m->za + 6 * p;
    double zc[6];
    for (int k = 0; k < 6; ++k) zc[k] = b <= 0.0 ? m->z0s[6 * p + k] : m->z0[6 * p + k] + zbp[k] * b;
    if (m->lateral[p] != 0.0 && b > m->b_corner[p]) { out->lo = INFINITY; out->hi = -INFINITY; return; }
    Interval f = {-INFINITY, INFINITY, 0.0, 0.0};
    friction_rows(&f, zc, zap, zbp);
    if (m->lateral[p] != 0.0 && f.lo <= f.hi) {
        double t_in = 0.0 < f.lo ? f.lo : (0.0 > f.hi ? f.hi : 0.0);
        double rows_lo = f.lo, rows_hi = f.hi;
        for (int end_side = SIDE_UPPER; end_side >= SIDE_LOWER; --end_side) {
        if (side != SIDE_BOTH && side != end_side) continue;
        double sign = end_side == SIDE_UPPER ? 1.0 : -1.0;
        double rows_end = end_side == SIDE_UPPER ? rows_hi : -rows_lo;
        double reach = end_side == SIDE_UPPER ? out->hi : -out->lo; /* beyond it this limit does not bind */
        double st = sign * t_in;
        double far = rows_end < st + F_FAR ? rows_end : st + F_FAR;
        double cap = reach > st ? reach : st;
        if (cap < far) far = cap;
        double zt[6];
        for (int k = 0; k < 6; ++k) zt[k] = sign * zap[k];
        double *last = m->last + 6 * p + 3 * end_side;
        double guess = sign * (last[1] + last[2] * (b - last[0])); /* nan before the first search */
        double end = sign * upper_end(zc, zt, st, far, guess, evals);
        int free_end = (sign * end >= far) && (far < rows_end);
        double *bound = end_side == SIDE_UPPER ? &f.hi : &f.lo;
        double *slope = end_side == SIDE_UPPER ? &f.dhi : &f.dlo;
        if (free_end) {
            *bound = sign * INFINITY; *slope = 0.0;
        } else if (end != *bound) {
            double z_end[6];
            for (int k = 0; k < 6; ++k) z_end[k] = zc[k] + zap[k] * end;
            double g_a = sign * margin_slope(z_end, zap);
            double s_end = g_a < 0.0 ? -sign * margin_slope(z_end, zbp) / g_a : -sign * F_STEEP;
            if (isnan(s_end)) s_end = -sign * F_STEEP;
            if (s_end > F_STEEP) s_end = F_STEEP;
            if (s_end < -F_STEEP) s_end = -F_STEEP;
            *bound = end; *slope = s_end;
            last[0] = b; last[1] = end; last[2] = s_end;
        }
        }
    }
    if (f.lo > out->lo) { out->lo = f.lo; out->dlo = f.dlo; }
    if (f.hi < out->hi) { out->hi = f.hi; out->dhi = f.dhi; }
}

/* One motor limit's rows (current: lim 0, voltage: lim 1) of both wheels at b, on their own. */
static Interval motor_rows(const Model *m, int p, int lim, double b) {
    double root = sqrt((b > 0.0 ? b : 0.0) + SQRT_EPS);
    Interval r = {-INFINITY, INFINITY, 0.0, 0.0};
    double qmax = m->q_max[lim];
    for (int w = 0; w < 2; ++w) {
        const double *c = m->motor + ((p * 2 + lim) * 2 + w) * 5;
        double rest = c[3] * b + c[4] * root, slope = c[3] + 0.5 * c[4] / root;
        row(&r, c[0] + rest - qmax, c[2], slope);
        row(&r, -(c[1] + rest) - qmax, -c[2], -slope);
    }
    return r;
}

static void motors(const Model *m, int p, double b, Interval *out) {
    for (int lim = 0; lim < 2; ++lim) {
        if (m->motor_binds[2 * p + lim] == 0.0) continue;
        Interval r = motor_rows(m, p, lim, b);
        if (r.lo > out->lo) { out->lo = r.lo; out->dlo = r.dlo; }
        if (r.hi < out->hi) { out->hi = r.hi; out->dhi = r.dhi; }
    }
}

static Interval interval(const Model *m, int p, double b, int side, long *evals) {
    double *memo = m->last + 6 * m->n_pieces;
    if (memo[0] == (double)p && memo[1] == (double)side && memo[2] == b) {
        Interval same = {memo[3], memo[4], memo[5], memo[6]};
        return same;
    }
    Interval iv = {m->box_lo[p], m->box_hi[p], 0.0, 0.0};
    if (b > m->box_cap[p]) { iv.lo = INFINITY; iv.hi = -INFINITY; return iv; }
    motors(m, p, b, &iv);
    if (m->friction_binds[p] != 0.0) friction(m, p, b, side, &iv, evals);
    ++*evals;
    memo[0] = p; memo[1] = side; memo[2] = b; memo[3] = iv.lo; memo[4] = iv.hi; memo[5] = iv.dlo; memo[6] = iv.dhi;
    return iv;
}

/* Largest v in [0, v_hi] with phi(v) = v + sgn 2ds end(v) - target <= 0 (phi convex, increasing):
 * sgn = +1, end = lo (backward); sgn = -1, end = hi (forward). Newton's steps from above stay
 * above the root; the bracket's lower end, v = 0, is evaluated only when a step falls out of the
 * bracket (then the iteration bisects). */
static int implicit_root(const Model *m, int p, double ds2, double target, double v_hi, int side, double *out, long *evals, long *iters) {
    double sgn = side == SIDE_LOWER ? 1.0 : -1.0;
    Interval iv = interval(m, p, v_hi, side, evals);
    double end = side == SIDE_LOWER ? iv.lo : iv.hi, dend = side == SIDE_LOWER ? iv.dlo : iv.dhi;
    double phi = v_hi + sgn * ds2 * end - target;
    if (phi <= ROOT_TOL * ds2) { *out = v_hi; return STATUS_OK; }
    double vr = v_hi, pr = phi, dr = 1.0 + sgn * ds2 * dend;
    double vl = 0.0;
    int left_known = 0;
    for (int it = 0; it < ROOT_MAX_ITER; ++it) {
        ++*iters;
        double v = dr > 0.0 && isfinite(dr) && isfinite(pr) ? vr - pr / dr : -1.0;
        if (!(v > vl && v < vr)) {
            if (!left_known) {
                iv = interval(m, p, 0.0, side, evals);
                end = side == SIDE_LOWER ? iv.lo : iv.hi;
                double pl = sgn * ds2 * end - target;
                if (!(pl <= 0.0)) return STATUS_BRACKET;
                if (pl >= -ROOT_TOL * ds2) { *out = 0.0; return STATUS_OK; }
                left_known = 1;
            }
            v = 0.5 * (vl + vr);
        }
        iv = interval(m, p, v, side, evals);
        end = side == SIDE_LOWER ? iv.lo : iv.hi;
        dend = side == SIDE_LOWER ? iv.dlo : iv.dhi;
        double ph = v + sgn * ds2 * end - target;
        if (ph > ROOT_TOL * ds2 || !isfinite(ph)) {
            vr = v; pr = ph; dr = 1.0 + sgn * ds2 * dend;
        } else if (ph >= -ROOT_TOL * ds2) {
            *out = v; return STATUS_OK;
        } else {
            if (!left_known) { /* a Newton step landed below the root: v bounds it from below */
                iv = interval(m, p, 0.0, side, evals);
                end = side == SIDE_LOWER ? iv.lo : iv.hi;
                if (!(sgn * ds2 * end - target <= 0.0)) return STATUS_BRACKET;
                left_known = 1;
            }
            vl = v;
        }
        if (vr - vl <= 1e-15 * (vr > 1.0 ? vr : 1.0)) {
            if (!left_known) return STATUS_ITER;
            *out = vl; return STATUS_OK;
        }
    }
    return STATUS_ITER;
}

/* The model's data, one buffer of float64 (planmpc.planning.passes_c.CompiledModel lays it out):
 * box_cap, box_lo, box_hi (P each); z0, za, zb, z0s, zas (6 P each); lateral, b_corner,
 * friction_binds (P each); motor (20 P); q_max (2); motor_binds (2 P); scratch (6 P + 7). */
#define MODEL_ARGS int n_pieces, double *data
#define MODEL_INIT \
    Model m = model_of(n_pieces, data); \
    for (int k = 0; k < 6 * n_pieces + 7; ++k) m.last[k] = NAN; /* NAN never equals: no memo yet */

static Model model_of(int n_pieces, double *data) {
    int P = n_pieces;
    Model m;
    m.n_pieces = P;
    m.box_cap = data; m.box_lo = data + P; m.box_hi = data + 2 * P;
    m.z0 = data + 3 * P; m.za = data + 9 * P; m.zb = data + 15 * P; m.z0s = data + 21 * P; m.zas = data + 27 * P;
    m.lateral = data + 33 * P; m.b_corner = data + 34 * P; m.friction_binds = data + 35 * P;
    m.motor = data + 36 * P; m.q_max = data + 56 * P; m.motor_binds = data + 56 * P + 2;
    m.last = data + 58 * P + 2;
    return m;
}

static int is_empty(Interval iv) { return iv.lo > iv.hi; }

/* Before the passes: -1 when every piece admits an acceleration at standstill under each limit on
 * its own (as reachability.standstill_check asks), else the first piece that does not; and the
 * highest admissible b per piece (reachability.IntervalModel.piece_caps: the same trials, so the
 * same caps). Returns -2 when a piece has no finite cap. */
int planmpc_prepare(MODEL_ARGS, double tiny, double *piece_cap)
{
    MODEL_INIT
    long evals = 0;
    for (int p = 0; p < n_pieces; ++p) {
        Interval alone = {m.box_lo[p], m.box_hi[p], 0.0, 0.0};
        if (is_empty(alone) || m.box_cap[p] < 0.0) return p;
        for (int lim = 0; lim < 2; ++lim) {
            if (is_empty(motor_rows(&m, p, lim, 0.0))) return p; /* the motor rows at b = 0 on their own */
        }
        {
            const double *zs = m.z0s + 6 * p, *zas_p = m.zas + 6 * p, *zbp = m.zb + 6 * p;
            Interval f = {-INFINITY, INFINITY, 0.0, 0.0};
            friction_rows(&f, zs, zas_p, zbp);
            if (is_empty(f)) return p;
        }
    }
    for (int p = 0; p < n_pieces; ++p) {
        double upper = m.box_cap[p];
        if (m.lateral[p] != 0.0 && m.b_corner[p] < upper) upper = m.b_corner[p];
        if (!isfinite(upper)) return -2;
        Interval iv = {m.box_lo[p] > -tiny ? m.box_lo[p] : -tiny, m.box_hi[p] < tiny ? m.box_hi[p] : tiny, 0.0, 0.0};
        int ok;
        if (upper > m.box_cap[p]) ok = 0;
        else {
            motors(&m, p, upper, &iv);
            if (m.friction_binds[p] != 0.0) friction(&m, p, upper, SIDE_BOTH, &iv, &evals);
            ok = !is_empty(iv);
        }
        if (!ok) ok = !is_empty(interval(&m, p, upper, SIDE_BOTH, &evals));
        double lo = ok ? upper : 0.0, hi = upper;
        if (!ok) {
            for (int round = 0; round < 4; ++round) {
                double trial[33];
                int k = 0;
                for (int i = 0; i < 33; ++i) trial[i] = lo + (hi - lo) * ((double)i / 32.0);
                while (k < 33 && !is_empty(interval(&m, p, trial[k], SIDE_BOTH, &evals))) ++k;
                k = k > 0 ? k - 1 : 0;
                lo = trial[k];
                hi = trial[k + 1 < 33 ? k + 1 : 32];
            }
        }
        piece_cap[p] = lo;
    }
    return -1;
}

/* The friction set's cornering caps (constraints/friction.py, FrictionCircles._cornering_caps):
 * per lateral piece the highest b at which a = +-margin mu g are admissible. z0, za, zb (P, 6);
 * mu_g (P,) mu g; kappa (P,). cap (P,) out, inf on straights. */
int planmpc_cornering_caps(int n_pieces, const double *z0, const double *za, const double *zb, const double *lateral,
                           const double *mu_g, const double *kappa, double margin, double *cap)
{
    long evals = 0;
    for (int p = 0; p < n_pieces; ++p) {
        cap[p] = INFINITY;
        if (lateral[p] == 0.0) continue;
        const double *zbp = zb + 6 * p;
        double top = 3.0 * mu_g[p] / fabs(kappa[p]);
        for (int s = 0; s < 2; ++s) {
            double a = (s == 0 ? 1.0 : -1.0) * margin * mu_g[p];
            double base[6];
            for (int k = 0; k < 6; ++k) base[k] = z0[6 * p + k] + za[6 * p + k] * a;
            Interval r = {-INFINITY, INFINITY, 0.0, 0.0};
            friction_rows(&r, base, zbp, NULL); /* along b at fixed a */
            double t_out = r.hi < 0.0 ? 0.0 : (r.hi > top ? top : r.hi);
            double end = upper_end(base, zbp, 0.0, t_out, NAN, &evals);
            double pp = base[3] * base[3] - base[0] * base[0], qq = base[4] * base[4] - base[1] * base[1];
            double g = sqrt(pp > 0.0 ? pp : 0.0) + sqrt(qq > 0.0 ? qq : 0.0) - fabs(base[2]);
            double value = (r.lo <= 0.0 && g >= 0.0) ? end : 0.0;
            if (value < cap[p]) cap[p] = value;
        }
    }
    return 0;
}

/* The two passes and the check. grid: ds (N), node_cap (N + 1), then x (N + 1, the backward
 * pass) and b_out (N + 1, the result) written here. counts: [evaluations, root iterations]. */
int planmpc_passes(MODEL_ARGS, int n, const int *piece, double *grid, double b_start, double b_end, long *counts)
{
    MODEL_INIT
    const double *ds = grid, *node_cap = grid + n;
    double *x = grid + 2 * n + 1, *b_out = grid + 3 * n + 2;
    long evals = 0, iters = 0;
    int status;
    x[n] = b_end;
    for (int j = n - 1; j >= 0; --j) {
        int p = piece[j];
        double ds2 = 2.0 * ds[j], y = x[j + 1];
        Interval r = interval(&m, p, y, SIDE_LOWER, &evals);
        double v_hi = y - ds2 * r.lo;
        if (node_cap[j] < v_hi) v_hi = node_cap[j];
        if (!(v_hi >= 0.0)) return STATUS_BRACKET;
        if ((status = implicit_root(&m, p, ds2, y, v_hi, SIDE_LOWER, &x[j], &evals, &iters)) != STATUS_OK) return status;
    }
    if (x[0] < b_start) return STATUS_BRACKET;
    b_out[0] = b_start;
    for (int j = 0; j < n; ++j) {
        int p = piece[j];
        double ds2 = 2.0 * ds[j], y = b_out[j];
        Interval l = interval(&m, p, y, SIDE_UPPER, &evals);
        double v_hi = y + ds2 * l.hi;
        if (x[j + 1] < v_hi) v_hi = x[j + 1];
        if (!(v_hi >= 0.0)) return STATUS_BRACKET;
        if ((status = implicit_root(&m, p, ds2, y, v_hi, SIDE_UPPER, &b_out[j + 1], &evals, &iters)) != STATUS_OK) return status;
    }
    if (b_out[n] < b_end - 1e-9 * (b_end > 1.0 ? b_end : 1.0)) return STATUS_BRACKET;
    b_out[n] = b_end;
    /* the lower conditions at both ends of every interval (the upper ones hold by construction);
     * an interval whose ends are the backward pass's held them there already */
    for (int j = 0; j < n; ++j) {
        int p = piece[j];
        double a = (b_out[j + 1] - b_out[j]) / (2.0 * ds[j]);
        if (b_out[j] == x[j] && b_out[j + 1] == x[j + 1] && isfinite(a)) continue;
        Interval l = interval(&m, p, b_out[j], SIDE_LOWER, &evals);
        Interval r = interval(&m, p, b_out[j + 1], SIDE_LOWER, &evals);
        if (!isfinite(a)) return STATUS_NONFINITE;
        if (l.lo - a > CHECK_TOL || r.lo - a > CHECK_TOL) return STATUS_CHECK;
    }
    counts[0] = evals;
    counts[1] = iters;
    return STATUS_OK;
}

/* The limit row: the same passes on a point mass whose one constraint is the friction circle
 * a^2 + (kappa b)^2 <= (mu g)^2, with the cornering cap b <= mu g / |kappa| (a^2 at both ends).
 * kappa, mu_g: (N,) per interval. */
static double pm_end(double kappa, double mu_g, double b, double *slope) {
    double lat = kappa * b, rem = mu_g * mu_g - lat * lat;
    if (rem <= 0.0) { *slope = -F_STEEP; return 0.0; }
    double a = sqrt(rem);
    *slope = -kappa * lat / a;
    return a;
}

int planmpc_pointmass_passes(int n, const double *kappa, const double *mu_g, const double *ds, const double *node_cap,
                             double b_start, double b_end, double *x, double *b_out)
{
    x[n] = b_end;
    for (int pass = 0; pass < 2; ++pass) {
        for (int k = 0; k < n; ++k) {
            int j = pass == 0 ? n - 1 - k : k; /* backward: x_j from x_{j+1}; forward: b_{j+1} from b_j */
            double ds2 = 2.0 * ds[j], sl;
            double from = pass == 0 ? x[j + 1] : b_out[j];
            double v_hi = from + ds2 * pm_end(kappa[j], mu_g[j], from, &sl);
            double cap = pass == 0 ? node_cap[j] : x[j + 1];
            if (cap < v_hi) v_hi = cap;
            /* implicit: v - 2ds amax(v) <= from, amax concave decreasing: Newton from above */
            double v = v_hi;
            for (int it = 0; it < ROOT_MAX_ITER; ++it) {
                double am = pm_end(kappa[j], mu_g[j], v, &sl);
                double ph = v - ds2 * am - from;
                if (ph <= ROOT_TOL * ds2) break;
                double d = 1.0 - ds2 * sl;
                v = v - ph / d;
                if (v < 0.0) v = 0.0;
            }
            if (pass == 0) x[j] = v; else b_out[j + 1] = v;
        }
        if (pass == 0) b_out[0] = b_start;
    }
    return STATUS_OK;
}
