/* flexarm.cc - the flexible-link model of flexarm.h. Set-up and analysis use Eigen; the per-tick
 * functions (derivative, output) are plain loops over the precomputed arrays in
 * flexarm_derived_t, so they never allocate. Equation numbers are Saad (2003)'s. */
#include "sim/models/flexarm.h"

/* GCC 12 reports false "may be used uninitialized" inside Eigen 3.4's selfadjoint and
 * triangular kernels (a known false positive); the pragma covers the Eigen headers only (GCC keeps
 * diagnostic state by source location). */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Dense>
#pragma GCC diagnostic pop
#include <cfloat>
#include <cmath>
#include <complex>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>

#include "rig_command_t.h"

static_assert(FLEXARM_NAUX <= MODEL_MAX_SENSORS, "the flexarm's aux outputs (q_f included) must fit model_output_t");

namespace
{

using Eigen::MatrixXd;
using Eigen::VectorXd;
typedef Eigen::Matrix<double, 5, 5> Mat5;

const double INF = std::numeric_limits<double>::infinity();

/* --- shape functions ------------------------------------------------------------------------- */

/* phi_i, phi_i', phi_i'' at x for all nu shapes (outputs may be NULL). */
void eval_shapes(const flexarm_params_t *p, double x, double *phi, double *dphi, double *ddphi)
{
    const flexarm_derived_t *d = &p->d;
    const double len = p->beam_length, xi = x / len;
    for (int i = 0; i < d->nu; i++) {
        double v = 0, v1 = 0, v2 = 0;
        switch (d->shapes) {
        case FLEXARM_SHAPES_POL: { /* (x/L)^(i+2) */
            int k = i + 2;
            v = std::pow(xi, k);
            v1 = k * std::pow(xi, k - 1) / len;
            v2 = k * (k - 1) * std::pow(xi, k - 2) / (len * len);
            break;
        }
        case FLEXARM_SHAPES_CSC: {
            /* element e holding x; per-element form (5.8): v = L1 y_e + L2 y_e+1 + L3 y''_e + L4 y''_e+1 */
            int last = d->nu - 1, e = 0;
            while (e < last - 1 && x > d->node[e + 1]) e++;
            double h = d->node[e + 1] - d->node[e], s = (x - d->node[e]) / h;
            double y0 = d->node_y[i][e], y1 = d->node_y[i][e + 1];
            double c0 = (i == e), c1 = (i == e + 1);
            v = (1 - s) * y0 + s * y1 + h * h / 6 * (c0 * (-s * s * s + 3 * s * s - 2 * s) + c1 * (s * s * s - s));
            v1 = (y1 - y0) / h + h / 6 * (c0 * (-3 * s * s + 6 * s - 2) + c1 * (3 * s * s - 1));
            v2 = c0 * (1 - s) + c1 * s;
            break;
        }
        default: { /* eigenfunctions: coef on cos, sin, exp(-lam xi), exp(lam (xi - 1)), xi */
            const double *a = d->coef[i], lam = d->lambda[i];
            double c = std::cos(lam * xi), sn = std::sin(lam * xi);
            double em = std::exp(-lam * xi), ep = std::exp(lam * (xi - 1));
            v = a[0] * c + a[1] * sn + a[2] * em + a[3] * ep + a[4] * xi;
            v1 = (lam * (-a[0] * sn + a[1] * c - a[2] * em + a[3] * ep) + a[4]) / len;
            v2 = lam * lam * (-a[0] * c - a[1] * sn + a[2] * em + a[3] * ep) / (len * len);
            break;
        }
        }
        if (phi) phi[i] = v;
        if (dphi) dphi[i] = v1;
        if (ddphi) ddphi[i] = v2;
    }
}

/* Boundary-condition matrix of the beam eigenproblem in xi = x/L on the basis of
 * eval_shapes, unknowns a = coef. Rows: the hub coupling of the pinned ODE
 * phi'''' + (rho x / I_m) phi''_0 - beta^4 phi = 0 (its particular solution a5 xi,
 * a5 = phi_xixi(0) / (mu3 lam^4); a5 = 0 when clamped), phi(0) = 0, phi'(0) = 0, and the tip
 * shear and moment conditions (B.14)-(B.15) (mu3 -> infinity for clamped). Each row is scaled
 * to unit norm: a positive factor, so the determinant keeps its sign changes. */
struct eigenproblem_t {
    bool pinned;
    double mu1, mu2, mu3, mu4, mu5;
};

Mat5 bc_matrix(const eigenproblem_t &ep, double lam)
{
    double c = std::cos(lam), s = std::sin(lam), e = std::exp(-lam);
    double l2 = lam * lam, l3 = l2 * lam, l4 = l3 * lam;
    /* basis values and xi-derivatives at xi = 1 and xi = 0 */
    double d0[5] = { c, s, e, 1, 1 }, d1[5] = { -lam * s, lam * c, -lam * e, lam, 1 };
    double d2[5] = { -l2 * c, -l2 * s, l2 * e, l2, 0 }, d3[5] = { l3 * s, -l3 * c, -l3 * e, l3, 0 };
    double z0[5] = { 1, 0, 1, e, 0 }, z1[5] = { 0, lam, -lam, lam * e, 1 }, z2[5] = { -l2, 0, l2, l2 * e, 0 };
    double k1 = ep.pinned ? (ep.mu2 + ep.mu4) / ep.mu3 : 0;
    double k2 = ep.pinned ? (ep.mu1 + ep.mu4 + ep.mu5) / ep.mu3 : 0;
    Mat5 a;
    for (int j = 0; j < 5; j++) {
        a(0, j) = ep.pinned ? -z2[j] / l2 + (j == 4 ? ep.mu3 * l2 : 0) : (j == 4);
        a(1, j) = z0[j];
        a(2, j) = z1[j];
        a(3, j) = (d3[j] - k1 * z2[j] + ep.mu2 * l4 * d0[j] + ep.mu4 * l4 * d1[j]) / l3;
        a(4, j) = (d2[j] + k2 * z2[j] - (ep.mu1 + ep.mu5) * l4 * d1[j] - ep.mu4 * l4 * d0[j]) / l2;
    }
    for (int r = 0; r < 5; r++) a.row(r) /= a.row(r).norm();
    return a;
}

double bc_det(const eigenproblem_t &ep, double lam) { return bc_matrix(ep, lam).partialPivLu().determinant(); }

/* The first NU roots lambda_i of det = 0 by a scan (step 0.01, finer than any root spacing
 * of these problems) and bisection to machine precision; the null vectors give coef. */
int eigenfunctions(flexarm_params_t *p, const eigenproblem_t &ep, char err[ERR_LEN])
{
    flexarm_derived_t *d = &p->d;
    const double step = 0.01, lam_max = (d->nu + 4) * M_PI;
    double lo = 0.05, flo = bc_det(ep, lo);
    int found = 0;
    while (found < d->nu && lo < lam_max) {
        double hi = lo + step, fhi = bc_det(ep, hi);
        if (flo == 0 || (flo < 0) != (fhi < 0)) {
            double a = lo, b = hi, fa = flo;
            for (int it = 0; it < 200 && b - a > 4 * DBL_EPSILON * b; it++) {
                double mid = 0.5 * (a + b), fm = bc_det(ep, mid);
                if ((fm < 0) == (fa < 0) && fm != 0) {
                    a = mid;
                    fa = fm;
                } else b = mid;
            }
            double lam = 0.5 * (a + b);
            Eigen::JacobiSVD<Mat5> svd(bc_matrix(ep, lam), Eigen::ComputeFullV);
            Eigen::Matrix<double, 5, 1> v = svd.matrixV().col(4);
            d->lambda[found] = lam;
            for (int k = 0; k < 5; k++) d->coef[found][k] = v(k);
            found++;
        }
        lo = hi;
        flo = fhi;
    }
    if (found < d->nu) {
        snprintf(err, ERR_LEN, "flexarm: model.shapes = %s: found only %d of %d eigenvalues below lambda = %g",
                 p->shapes, found, d->nu, lam_max);
        return -1;
    }
    return 0;
}


/* cs-c: nodes and, for each shape j (y''_i = delta_ij), the nodal displacements from the
 * clamped base (4.23), y_0 = 0 and 6 y_1 = h_0^2 (2 y''_0 + y''_1), and the slope continuity
 * at the interior nodes (4.22); unknowns y_1 .. y_n: C Y = A Y''. */
void splines(flexarm_params_t *p)
{
    flexarm_derived_t *d = &p->d;
    const int ne = d->nu - 1;
    const double len = p->beam_length;
    double *x = d->node;
    x[0] = 0;
    if (!strcmp(p->mesh, "nested")) { /* TAB 5.2: halve the leftmost longest element */
        x[1] = len;
        for (int count = 1; count < ne; count++) {
            int best = 0;
            for (int e = 1; e < count; e++) /* strictly longer (halving is exact up to rounding) */
                if (x[e + 1] - x[e] > (x[best + 1] - x[best]) * (1 + 1e-9)) best = e;
            for (int k = count + 1; k > best + 1; k--) x[k] = x[k - 1];
            x[best + 1] = 0.5 * (x[best] + x[best + 2]);
        }
    } else {
        for (int i = 1; i <= ne; i++) x[i] = len * i / ne;
    }
    x[ne] = len;
    MatrixXd c = MatrixXd::Zero(ne, ne), a = MatrixXd::Zero(ne, ne + 1);
    double h0 = x[1] - x[0];
    c(0, 0) = 6;
    a(0, 0) = 2 * h0 * h0;
    a(0, 1) = h0 * h0;
    for (int i = 1; i < ne; i++) { /* row i: node i; column k: y_(k+1) */
        double hm = x[i] - x[i - 1], hp = x[i + 1] - x[i];
        c(i, i) = 6 / hp;
        c(i, i - 1) = -6 / hp - 6 / hm;
        if (i >= 2) c(i, i - 2) = 6 / hm;
        a(i, i - 1) = hm;
        a(i, i) = 2 * (hm + hp);
        a(i, i + 1) = hp;
    }
    MatrixXd t = c.partialPivLu().solve(a); /* Y = T Y'' */
    for (int j = 0; j <= ne; j++) {
        d->node_y[j][0] = 0;
        for (int i = 1; i <= ne; i++) d->node_y[j][i] = t(i - 1, j);
    }
}

/* --- matrices (3.16)-(3.18) -------------------------------------------------------------------- */

/* 10-point Gauss-Legendre on [-1, 1] (Newton on P_10): exact to degree 19. */
void gauss_legendre(double *xs, double *ws, int n)
{
    for (int i = 0; i < n; i++) {
        double x = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1;
        for (int it = 0; it < 100; it++) {
            double p0 = 1, p1 = x;
            for (int k = 2; k <= n; k++) {
                double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1);
            double dx = p1 / dp;
            x -= dx;
            if (std::fabs(dx) < 1e-16) break;
        }
        xs[i] = x;
        ws[i] = 2 / ((1 - x * x) * dp * dp);
    }
}

/* Integrates the shape products over [0, L] and forms the model matrices into p->d. Panels: the
 * spline elements (exact), else 32 equal ones (eigenfunctions up to lambda ~ 25: error ~1e-16). */
void integrate(flexarm_params_t *p)
{
    flexarm_derived_t *d = &p->d;
    const int nu = d->nu;
    const double len = p->beam_length, rho = p->beam_density, ei = p->beam_stiffness;
    const double mc = p->payload_mass, ic = p->payload_inertia, rc = p->payload_offset, g = d->g;
    double xs[10], ws[10];
    gauss_legendre(xs, ws, 10);
    double edges[FLEXARM_MAX_MODES + 33];
    int panels;
    if (d->shapes == FLEXARM_SHAPES_CSC) {
        panels = nu - 1;
        for (int i = 0; i <= panels; i++) edges[i] = d->node[i];
    } else {
        panels = 32;
        for (int i = 0; i <= panels; i++) edges[i] = len * i / panels;
    }
    MatrixXd s0 = MatrixXd::Zero(nu, nu), s1 = s0, sfs = s0, slx = s0, s2 = s0;
    VectorXd bx = VectorXd::Zero(nu), b0 = bx;
    double phi[FLEXARM_MAX_MODES], dphi[FLEXARM_MAX_MODES], ddphi[FLEXARM_MAX_MODES];
    for (int k = 0; k < panels; k++) {
        double a = edges[k], b = edges[k + 1];
        for (int q = 0; q < 10; q++) {
            double x = 0.5 * (a + b) + 0.5 * (b - a) * xs[q], w = 0.5 * (b - a) * ws[q];
            eval_shapes(p, x, phi, dphi, ddphi);
            Eigen::Map<VectorXd> f(phi, nu), f1(dphi, nu), f2(ddphi, nu);
            s0 += w * f * f.transpose();
            s1 += w * f1 * f1.transpose();
            sfs += w * 0.5 * (len * len - x * x) * f1 * f1.transpose(); /* int x int_0^x = int (L^2 - s^2)/2 */
            slx += w * (len - x) * f1 * f1.transpose();
            s2 += w * f2 * f2.transpose();
            bx += w * x * f;
            b0 += w * f;
        }
    }
    eval_shapes(p, len, d->phi_l, d->dphi_l, NULL);
    Eigen::Map<VectorXd> fl(d->phi_l, nu), dfl(d->dphi_l, nu);
    MatrixXd tip = fl * fl.transpose(), dtip = dfl * dfl.transpose(),
             cross = fl * dfl.transpose() + dfl * fl.transpose();
    VectorXd beta = rho * bx + mc * (len + rc) * fl + d->ip * dfl;
    MatrixXd mff = rho * s0 + mc * tip + (ic + mc * rc * rc) * dtip + mc * rc * cross;
    MatrixXd crr = rho * s0 + mc * tip + mc * rc * cross - rho * sfs - mc * (len + rc) * s1 - mc * rc * len * dtip;
    MatrixXd kff = ei * s2;
    VectorXd grf = rho * g * b0 + mc * g * (fl + rc * dfl);
    MatrixXd gff = rho * g * slx + mc * g * s1 + mc * g * rc * dtip;
    d->grr = 0.5 * rho * g * len * len + mc * g * (len + rc);
    for (int i = 0; i < nu; i++) {
        d->beta[i] = beta(i);
        d->grf[i] = grf(i);
        for (int j = 0; j < nu; j++) {
            /* symmetrise: the sums are symmetric up to rounding */
            d->mff[i][j] = 0.5 * (mff(i, j) + mff(j, i));
            d->crr[i][j] = 0.5 * (crr(i, j) + crr(j, i));
            d->kff[i][j] = 0.5 * (kff(i, j) + kff(j, i));
            d->bff[i][j] = p->beam_damping * d->kff[i][j];
            d->gff[i][j] = 0.5 * (gff(i, j) + gff(j, i));
        }
    }
}

/* Eigenfunction normalisation: cp M_ff = I (B.54), cf rho int phi^2 = 1, bp (4.14); sign:
 * phi_i(L) > 0. Needs a first integrate() with the raw null vectors. */
void normalise(flexarm_params_t *p)
{
    flexarm_derived_t *d = &p->d;
    const double len = p->beam_length, rho = p->beam_density, ei = p->beam_stiffness;
    for (int i = 0; i < d->nu; i++) {
        double norm2;
        if (d->shapes == FLEXARM_SHAPES_CP) {
            norm2 = d->mff[i][i];
        } else if (d->shapes == FLEXARM_SHAPES_CF) { /* the beam's share of M_ff: rho int phi^2 */
            norm2 = d->mff[i][i] - p->payload_mass * d->phi_l[i] * d->phi_l[i] -
                    (p->payload_inertia + p->payload_mass * p->payload_offset * p->payload_offset) * d->dphi_l[i] *
                        d->dphi_l[i] -
                    2 * p->payload_mass * p->payload_offset * d->phi_l[i] * d->dphi_l[i];
        } else { /* bp: M_ii - I_t (EI phi''_0 / (I_m omega^2))^2, the system mode's mass */
            double dd0[FLEXARM_MAX_MODES];
            eval_shapes(p, 0, NULL, NULL, dd0);
            double w2 = ei * std::pow(d->lambda[i] / len, 4) / rho;
            double th = ei * dd0[i] / (p->hub_inertia * w2);
            norm2 = d->mff[i][i] - d->it * th * th;
        }
        double s = 1 / std::sqrt(norm2);
        if (d->phi_l[i] < 0) s = -s;
        for (int k = 0; k < 5; k++) d->coef[i][k] *= s;
    }
}

/* M0 = M(q_f = 0), its inverse and the linear state model (7.1). */
void mk_matrices(const flexarm_params_t *p, MatrixXd &m0, MatrixXd &k, MatrixXd &b);

int linear_model(flexarm_params_t *p, char err[ERR_LEN])
{
    flexarm_derived_t *d = &p->d;
    const int n = d->n;
    MatrixXd m0, k, b;
    mk_matrices(p, m0, k, b);
    Eigen::LLT<MatrixXd> llt(m0);
    if (llt.info() != Eigen::Success) {
        snprintf(err, ERR_LEN, "flexarm: mass matrix not positive definite (model.shapes = %s, model.modes = %d)",
                 p->shapes, d->nu);
        return -1;
    }
    MatrixXd minv = llt.solve(MatrixXd::Identity(n, n));
    MatrixXd mk = minv * k, mb = minv * b;
    for (int r = 0; r < FLEXARM_MAX_NX; r++) {
        d->b[r] = 0;
        for (int c = 0; c < FLEXARM_MAX_NX; c++) d->a[r][c] = 0;
    }
    for (int i = 0; i < n; i++) {
        d->a[i][n + i] = 1;
        d->b[n + i] = minv(i, 0);
        for (int j = 0; j < n; j++) {
            d->minv[i][j] = 0.5 * (minv(i, j) + minv(j, i));
            d->a[n + i][j] = -mk(i, j);
            d->a[n + i][n + j] = -mb(i, j);
        }
    }
    return 0;
}

/* M0 and K as Eigen matrices (analysis). */
void mk_matrices(const flexarm_params_t *p, MatrixXd &m0, MatrixXd &k, MatrixXd &b)
{
    const flexarm_derived_t *d = &p->d;
    const int n = d->n, nu = d->nu;
    m0 = MatrixXd::Zero(n, n);
    k = MatrixXd::Zero(n, n);
    b = MatrixXd::Zero(n, n);
    m0(0, 0) = d->it;
    b(0, 0) = p->hub_friction;
    for (int i = 0; i < nu; i++) {
        m0(0, i + 1) = m0(i + 1, 0) = d->beta[i];
        for (int j = 0; j < nu; j++) {
            m0(i + 1, j + 1) = d->mff[i][j];
            k(i + 1, j + 1) = d->kff[i][j];
            b(i + 1, j + 1) = d->bff[i][j];
        }
    }
}

/* --- model_t callbacks ------------------------------------------------------------------------ */

void model_derivative(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    flexarm_derivative(static_cast<const flexarm_params_t *>(m->params), x, u[0], f, dx);
}

void model_jacobian(const model_t *m, const double *x, const double *u, const double *f, double *a)
{
    const flexarm_derived_t *d = &static_cast<const flexarm_params_t *>(m->params)->d;
    for (int r = 0; r < d->nx; r++)
        for (int c = 0; c < d->nx; c++) a[r * d->nx + c] = d->a[r][c];
}

void model_output(const model_t *m, const double *x, const double *u, const double *f, model_output_t *out)
{
    const flexarm_params_t *p = static_cast<const flexarm_params_t *>(m->params);
    const flexarm_derived_t *d = &p->d;
    const double *qf = x + 1, *qfd = x + d->n + 1;
    out->position[0] = x[0];
    out->velocity[0] = x[d->n];
    out->effort[0] = u ? u[0] : NAN;
    out->current[0] = NAN; /* a pure torque source: no motor circuit in the thesis */
    out->num_strain = (int)p->gauges;
    for (int g = 0; g < p->gauges; g++) {
        double v2 = 0;
        for (int i = 0; i < d->nu; i++) v2 += d->gauge_ddphi[g][i] * qf[i];
        out->strain[g] = 0.5 * p->beam_thickness * v2;
    }
    out->num_force = 1;
    out->force[0] = f ? f[0] : 0;
    double v = 0, vd = 0;
    for (int i = 0; i < d->nu; i++) {
        v += d->phi_l[i] * qf[i];
        vd += d->phi_l[i] * qfd[i];
    }
    out->num_aux = FLEXARM_AUX_QF + d->nu;
    out->aux[FLEXARM_AUX_TIP_DEFLECTION] = v;
    out->aux[FLEXARM_AUX_TIP_VELOCITY] = vd;
    for (int i = 0; i < d->nu; i++) out->aux[FLEXARM_AUX_QF + i] = qf[i];
}

/* --- configuration ------------------------------------------------------------------------------ */

#define NUM(key, member, lo, hi, dflt) CONFIG_FIELD_DOUBLE(flexarm_params_t, key, member, lo, hi, dflt)
#define INT(key, member, lo, hi, dflt) CONFIG_FIELD_INT(flexarm_params_t, key, member, lo, hi, dflt)
#define STR(key, member, dflt) CONFIG_FIELD_STRING(flexarm_params_t, key, member, dflt)
#define POS DBL_MIN /* strictly positive, as the config engine spells it */
#define BIG 1e12
#define GAUGE(k) NUM("model.gauge" #k ".position", gauge_position[k - 1], 0, BIG, "0")

const config_field_t fields[] = {
    NUM("model.hub.inertia", hub_inertia, POS, BIG, NULL),
    NUM("model.hub.friction", hub_friction, 0, BIG, NULL),
    NUM("model.beam.length", beam_length, POS, BIG, NULL),
    NUM("model.beam.mass_per_length", beam_density, POS, BIG, NULL),
    NUM("model.beam.bending_stiffness", beam_stiffness, POS, BIG, NULL),
    NUM("model.beam.damping", beam_damping, 0, BIG, NULL),
    NUM("model.beam.thickness", beam_thickness, 0, BIG, "0"),
    NUM("model.payload.mass", payload_mass, 0, BIG, NULL),
    NUM("model.payload.inertia", payload_inertia, 0, BIG, NULL),
    NUM("model.payload.offset", payload_offset, 0, BIG, "0"),
    STR("model.plane", plane, NULL),
    STR("model.dynamics", dynamics, "nonlinear"),
    STR("model.shapes", shapes, NULL),
    STR("model.mesh", mesh, "uniform"),
    INT("model.modes", modes, 1, FLEXARM_MAX_MODES, NULL),
    INT("model.gauges", gauges, 0, FLEXARM_MAX_GAUGES, "0"),
    GAUGE(1),
    GAUGE(2),
    GAUGE(3),
    GAUGE(4),
    GAUGE(5),
    GAUGE(6),
    GAUGE(7),
    GAUGE(8),
    NUM("model.initial_angle", initial_angle, -1e3, 1e3, "0"),
};
static_assert(FLEXARM_MAX_GAUGES == 8, "one model.gaugeK.position key per gauge");

int lookup(const char *value, const char *const *names, int count)
{
    for (int i = 0; i < count; i++)
        if (!strcmp(value, names[i])) return i;
    return -1;
}

}   // namespace

/* --- public functions ------------------------------------------------------------------------- */

extern "C" {

void flexarm_default_params(flexarm_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->hub_inertia = 0.01;
    p->hub_friction = 0.05;
    p->beam_length = 1.1;
    p->beam_density = 0.624;
    p->beam_stiffness = 12.85;
    p->beam_damping = 0.001;
    p->beam_thickness = 3.1e-3;
    p->payload_mass = 0.31;
    p->payload_inertia = 0.0037;
    p->payload_offset = 0;
    snprintf(p->plane, sizeof p->plane, "horizontal");
    snprintf(p->dynamics, sizeof p->dynamics, "nonlinear");
    snprintf(p->shapes, sizeof p->shapes, "cp");
    snprintf(p->mesh, sizeof p->mesh, "uniform");
    p->modes = 3;
}

const config_field_t *flexarm_config_fields(size_t *n)
{
    *n = sizeof fields / sizeof fields[0];
    return fields;
}

void flexarm_shape(const flexarm_params_t *p, double x, double *phi, double *dphi, double *ddphi)
{
    eval_shapes(p, x, phi, dphi, ddphi);
}

void flexarm_deflection(const flexarm_params_t *p, const double *qf, double x, double *v, double *dv, double *ddv)
{
    double phi[FLEXARM_MAX_MODES], dphi[FLEXARM_MAX_MODES], ddphi[FLEXARM_MAX_MODES];
    eval_shapes(p, x, phi, dphi, ddphi);
    double s0 = 0, s1 = 0, s2 = 0;
    for (int i = 0; i < p->d.nu; i++) {
        s0 += phi[i] * qf[i];
        s1 += dphi[i] * qf[i];
        s2 += ddphi[i] * qf[i];
    }
    if (v) *v = s0;
    if (dv) *dv = s1;
    if (ddv) *ddv = s2;
}

void flexarm_derivative(const flexarm_params_t *p, const double *x, double tau, const double *f, double *dx)
{
    const flexarm_derived_t *d = &p->d;
    const int n = d->n, nu = d->nu;
    const double *qf = x + 1, *qd = x + n, *qfd = x + n + 1;
    const double th = x[0], thd = qd[0], force = f ? f[0] : 0;
    /* r = generalised forces minus everything but M qdd */
    double r[FLEXARM_MAX_N];
    r[0] = tau + force * p->beam_length - p->hub_friction * thd;
    for (int i = 0; i < nu; i++) {
        double s = force * d->phi_l[i];
        for (int j = 0; j < nu; j++) s -= d->bff[i][j] * qfd[j] + d->kff[i][j] * qf[j];
        r[i + 1] = s;
    }
    double mrr = 0; /* q_f^T C_rr q_f: the deflection-dependent hub inertia */
    if (d->dynamics != FLEXARM_LINEAR) {
        const double sn = std::sin(th), cs = std::cos(th);
        double grfq = 0;
        for (int i = 0; i < nu; i++) grfq += d->grf[i] * qf[i];
        r[0] -= d->grr * sn + cs * grfq;
        for (int i = 0; i < nu; i++) r[i + 1] -= d->grf[i] * sn;
        if (d->dynamics == FLEXARM_NONLINEAR) {
            double qcqd = 0, qgq = 0;
            for (int i = 0; i < nu; i++) {
                double cq = 0, gq = 0;
                for (int j = 0; j < nu; j++) {
                    cq += d->crr[i][j] * qf[j];
                    gq += d->gff[i][j] * qf[j];
                }
                mrr += qf[i] * cq;
                qcqd += cq * qfd[i];
                qgq += qf[i] * gq;
                r[i + 1] += thd * thd * cq - cs * gq; /* centrifugal stiffening, gravity stiffness */
            }
            /* Coriolis, and the hub share of the 1/2 cos th q_f^T G_ff q_f potential */
            r[0] += -2 * thd * qcqd + 0.5 * sn * qgq;
        }
    }
    /* qdd = M(q)^-1 r; M(q) = M0 + mrr e0 e0^T, so Sherman-Morrison on the precomputed M0^-1
     * replaces a factorisation per call */
    double a[FLEXARM_MAX_N];
    for (int i = 0; i < n; i++) {
        double s = 0;
        for (int j = 0; j < n; j++) s += d->minv[i][j] * r[j];
        a[i] = s;
    }
    if (mrr != 0) {
        double k = mrr * a[0] / (1 + mrr * d->minv[0][0]);
        for (int i = 0; i < n; i++) a[i] -= k * d->minv[i][0];
    }
    for (int i = 0; i < n; i++) {
        dx[i] = qd[i];
        dx[n + i] = a[i];
    }
}

void flexarm_mass_matrix(const flexarm_params_t *p, const double *q, double *mq)
{
    const flexarm_derived_t *d = &p->d;
    const int n = d->n, nu = d->nu;
    double mrr = 0;
    if (d->dynamics == FLEXARM_NONLINEAR)
        for (int i = 0; i < nu; i++)
            for (int j = 0; j < nu; j++) mrr += q[1 + i] * d->crr[i][j] * q[1 + j];
    mq[0] = d->it + mrr;
    for (int i = 0; i < nu; i++) {
        mq[i + 1] = mq[(i + 1) * n] = d->beta[i];
        for (int j = 0; j < nu; j++) mq[(i + 1) * n + j + 1] = d->mff[i][j];
    }
}

void flexarm_coriolis_matrix(const flexarm_params_t *p, const double *q, const double *qd, double *c)
{
    const flexarm_derived_t *d = &p->d;
    const int n = d->n, nu = d->nu;
    for (int i = 0; i < n * n; i++) c[i] = 0;
    if (d->dynamics != FLEXARM_NONLINEAR) return;
    /* (3.25): [[q_f^T C_rr qd_f, thd q_f^T C_rr], [-thd C_rr q_f, 0]] */
    for (int i = 0; i < nu; i++) {
        double cq = 0, cqd = 0;
        for (int j = 0; j < nu; j++) {
            cq += d->crr[i][j] * q[1 + j];
            cqd += d->crr[i][j] * qd[1 + j];
        }
        c[0] += q[1 + i] * cqd;
        c[i + 1] = qd[0] * cq;        /* row 0: thd (C_rr q_f)^T */
        c[(i + 1) * n] = -qd[0] * cq; /* column 0 */
    }
}

double flexarm_energy(const flexarm_params_t *p, const double *x)
{
    const flexarm_derived_t *d = &p->d;
    const int n = d->n, nu = d->nu;
    double mq[FLEXARM_MAX_N * FLEXARM_MAX_N];
    flexarm_mass_matrix(p, x, mq);
    const double *qd = x + n, *qf = x + 1;
    double t = 0, v = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) t += 0.5 * qd[i] * mq[i * n + j] * qd[j];
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nu; j++) v += 0.5 * qf[i] * d->kff[i][j] * qf[j];
    if (d->dynamics != FLEXARM_LINEAR) {
        const double sn = std::sin(x[0]), cs = std::cos(x[0]);
        v -= d->grr * cs;
        for (int i = 0; i < nu; i++) {
            v += sn * d->grf[i] * qf[i];
            if (d->dynamics == FLEXARM_NONLINEAR)
                for (int j = 0; j < nu; j++) v += 0.5 * cs * qf[i] * d->gff[i][j] * qf[j];
        }
    }
    return t + v;
}

int flexarm_equilibrium(const flexarm_params_t *p, double theta, double *qf, double *tau)
{
    const flexarm_derived_t *d = &p->d;
    const int nu = d->nu;
    const double sn = std::sin(theta), cs = std::cos(theta);
    if (d->dynamics == FLEXARM_LINEAR || d->g == 0) {
        for (int i = 0; i < nu; i++) qf[i] = 0;
        if (tau) *tau = 0;
        return 0;
    }
    typedef Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, FLEXARM_MAX_MODES, FLEXARM_MAX_MODES> Mat;
    typedef Eigen::Matrix<double, Eigen::Dynamic, 1, 0, FLEXARM_MAX_MODES, 1> Vec;
    Mat k(nu, nu);
    Vec rhs(nu);
    const bool gff = d->dynamics == FLEXARM_NONLINEAR;
    for (int i = 0; i < nu; i++) {
        rhs(i) = -sn * d->grf[i];
        for (int j = 0; j < nu; j++) k(i, j) = d->kff[i][j] + (gff ? cs * d->gff[i][j] : 0);
    }
    Eigen::FullPivLU<Mat> lu(k);
    if (!lu.isInvertible()) return -1; /* buckled: gravity cancels the stiffness (upright arm) */
    Vec sol = lu.solve(rhs);
    double t = d->grr * sn, qgq = 0;
    for (int i = 0; i < nu; i++) {
        qf[i] = sol(i);
        t += cs * d->grf[i] * sol(i);
        if (gff)
            for (int j = 0; j < nu; j++) qgq += sol(i) * d->gff[i][j] * sol(j);
    }
    if (tau) *tau = t - 0.5 * sn * qgq;
    return 0;
}

void flexarm_alpha_output(const flexarm_params_t *p, double alpha, double *c)
{
    const flexarm_derived_t *d = &p->d;
    for (int i = 0; i < d->nx; i++) c[i] = 0;
    c[d->n] = 1;
    for (int i = 0; i < d->nu; i++) c[d->n + 1 + i] = alpha / p->beam_length * d->phi_l[i];
}

int flexarm_modes(const flexarm_params_t *p, double *freq_hz, double *alpha)
{
    const flexarm_derived_t *d = &p->d;
    MatrixXd m0, k, b;
    mk_matrices(p, m0, k, b);
    Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> es(k, m0); /* K u = w^2 M0 u, u^T M0 u = 1 */
    if (es.info() != Eigen::Success) return -1;
    for (int m = 0; m < d->nu; m++) { /* eigenvalue 0 is the rigid mode */
        double w2 = es.eigenvalues()(m + 1);
        freq_hz[m] = std::sqrt(w2 > 0 ? w2 : 0) / (2 * M_PI);
        if (alpha) {
            VectorXd u = es.eigenvectors().col(m + 1);
            double vl = 0;
            for (int i = 0; i < d->nu; i++) vl += d->phi_l[i] * u(i + 1);
            alpha[m] = std::fabs(vl) > 1e-14 * u.norm() ? -p->beam_length * u(0) / vl : INF;
        }
    }
    return d->nu;
}

double flexarm_alpha_critical(const flexarm_params_t *p)
{
    double f[FLEXARM_MAX_MODES], a[FLEXARM_MAX_MODES], best = INF;
    int n = flexarm_modes(p, f, a);
    for (int i = 0; i < n; i++)
        if (a[i] > 0 && a[i] < best) best = a[i];
    return best;
}

void flexarm_alpha_shapes(const flexarm_params_t *p, double *alpha)
{
    const flexarm_derived_t *d = &p->d;
    for (int i = 0; i < d->nu; i++)
        alpha[i] = d->phi_l[i] != 0 ? p->beam_length * d->beta[i] / (d->it * d->phi_l[i]) : INF;
}

}   // extern "C"

namespace
{

/* Re G_alpha(j w) = a + alpha b for the damped linear model: G_alpha(s) = s c_alpha^T
 * (s^2 M0 + s B + K)^-1 e0 with c_alpha = (1, alpha phi_L / L). */
void re_g_alpha(const flexarm_params_t *p, const MatrixXd &m0, const MatrixXd &k, const MatrixXd &b, double w,
                double *a, double *bb)
{
    const flexarm_derived_t *d = &p->d;
    typedef std::complex<double> cd;
    Eigen::MatrixXcd z = k.cast<cd>() - w * w * m0.cast<cd>() + cd(0, w) * b.cast<cd>();
    Eigen::VectorXcd e0 = Eigen::VectorXcd::Zero(d->n);
    e0(0) = 1;
    Eigen::VectorXcd h = z.partialPivLu().solve(e0);
    cd tip = 0;
    for (int i = 0; i < d->nu; i++) tip += d->phi_l[i] * h(i + 1);
    *a = -w * h(0).imag(); /* Re(j w z) = -w Im z */
    *bb = -w * tip.imag() / p->beam_length;
}

/* The alpha bound -a/b where b < 0 (alpha larger than this makes Re G negative there). */
double alpha_bound(const flexarm_params_t *p, const MatrixXd &m0, const MatrixXd &k, const MatrixXd &b, double logw)
{
    double a, bb;
    re_g_alpha(p, m0, k, b, std::exp(logw), &a, &bb);
    return bb < 0 ? -a / bb : INF;
}

}   // namespace

extern "C" double flexarm_alpha_passive(const flexarm_params_t *p)
{
    if (p->hub_friction == 0 && p->beam_damping == 0) return flexarm_alpha_critical(p);
    double f[FLEXARM_MAX_MODES];
    if (flexarm_modes(p, f, NULL) < 0) return NAN;
    MatrixXd m0, k, b;
    mk_matrices(p, m0, k, b);
    const double lo = std::log(2 * M_PI * f[0] / 1000), hi = std::log(2 * M_PI * f[p->d.nu - 1] * 1000);
    const int per_decade = 400, count = (int)((hi - lo) / std::log(10.0) * per_decade) + 2;
    const double step = (hi - lo) / (count - 1);
    double best = INF, prev2 = INF, prev = alpha_bound(p, m0, k, b, lo);
    for (int i = 1; i <= count; i++) {
        double cur = i < count ? alpha_bound(p, m0, k, b, lo + i * step) : INF;
        if (prev < INF && prev <= prev2 && prev <= cur) { /* local minimum: golden section */
            double a = lo + (i - 2) * step, c = lo + i * step;
            const double r = 0.5 * (std::sqrt(5.0) - 1);
            double x1 = c - r * (c - a), x2 = a + r * (c - a);
            double f1 = alpha_bound(p, m0, k, b, x1), f2 = alpha_bound(p, m0, k, b, x2);
            for (int it = 0; it < 80; it++) {
                if (f1 < f2) {
                    c = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = c - r * (c - a);
                    f1 = alpha_bound(p, m0, k, b, x1);
                } else {
                    a = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = a + r * (c - a);
                    f2 = alpha_bound(p, m0, k, b, x2);
                }
            }
            double m = f1 < f2 ? f1 : f2;
            if (prev < m) m = prev;
            if (m < best) best = m;
        }
        prev2 = prev;
        prev = cur;
    }
    return best;
}

/* --- init ---------------------------------------------------------------------------------------- */

static int bad(char err[ERR_LEN], const char *key, double value, const char *why)
{
    snprintf(err, ERR_LEN, "flexarm: %s = %g: %s", key, value, why);
    return -1;
}

static int not_one_of(char err[ERR_LEN], const char *key, const char *value, const char *names)
{
    snprintf(err, ERR_LEN, "flexarm: %s = %s: not %s", key, value, names);
    return -1;
}

/* rig-modal: the exact modes of the linear model (7.1), the per-mode alpha_k and alpha_c
 * (frictionless, this project's definition: flexarm.h), the largest passive alpha with the
 * model's damping, and the shape functions at the tip and the gauges. */
static void print_list(FILE *out, const char *name, int n, const double *v)
{
    fprintf(out, ",\"%s\":[", name);
    for (int i = 0; i < n; i++) {
        if (std::isfinite(v[i])) fprintf(out, "%s%.10g", i ? "," : "", v[i]);
        else fprintf(out, "%snull", i ? "," : "");
    }
    fputc(']', out);
}

static void modal_json(const model_t *m, FILE *out)
{
    const flexarm_params_t *p = static_cast<const flexarm_params_t *>(m->params);
    double freq[FLEXARM_MAX_MODES], alpha[FLEXARM_MAX_MODES], phi[FLEXARM_MAX_MODES];
    int n = flexarm_modes(p, freq, alpha);
    if (n < 0) return;
    print_list(out, "flexible_frequencies_hz", n, freq);
    print_list(out, "alpha_k", n, alpha);
    fprintf(out,
            ",\"alpha_c\":%.10g,\"alpha_c_definition\":\"smallest positive alpha_k: the residue "
            "theta_k (theta_k + alpha v_k(L)/L) of mode k in G_alpha changes sign (flexarm.h)\"",
            flexarm_alpha_critical(p));
    fprintf(out, ",\"alpha_passive_with_damping\":%.10g", flexarm_alpha_passive(p));
    flexarm_shape(p, p->beam_length, phi, NULL, NULL);
    print_list(out, "shapes_at_tip", (int)p->modes, phi);
    fprintf(out, ",\"shapes_ddphi_at_gauges\":[");
    for (int g = 0; g < p->gauges; g++) {
        flexarm_shape(p, p->gauge_position[g], NULL, NULL, phi);
        fprintf(out, "%s[", g ? "," : "");
        for (int i = 0; i < p->modes; i++) fprintf(out, "%s%.10g", i ? "," : "", phi[i]);
        fputc(']', out);
    }
    fputc(']', out);
}

/* The physical parameters: each finite and positive or non-negative as it must be. */
static int check_physics(const flexarm_params_t *p, char err[ERR_LEN])
{
    /* !(v > 0) also refuses NaN */
    if (!(p->hub_inertia > 0) || !std::isfinite(p->hub_inertia))
        return bad(err, "model.hub.inertia", p->hub_inertia, "must be > 0");
    if (!(p->hub_friction >= 0) || !std::isfinite(p->hub_friction))
        return bad(err, "model.hub.friction", p->hub_friction, "must be >= 0");
    if (!(p->beam_length > 0) || !std::isfinite(p->beam_length))
        return bad(err, "model.beam.length", p->beam_length, "must be > 0");
    if (!(p->beam_density > 0) || !std::isfinite(p->beam_density))
        return bad(err, "model.beam.mass_per_length", p->beam_density, "must be > 0");
    if (!(p->beam_stiffness > 0) || !std::isfinite(p->beam_stiffness))
        return bad(err, "model.beam.bending_stiffness", p->beam_stiffness, "must be > 0");
    if (!(p->beam_damping >= 0) || !std::isfinite(p->beam_damping))
        return bad(err, "model.beam.damping", p->beam_damping, "must be >= 0");
    if (!(p->beam_thickness >= 0) || !std::isfinite(p->beam_thickness))
        return bad(err, "model.beam.thickness", p->beam_thickness, "must be >= 0");
    if (!(p->payload_mass >= 0) || !std::isfinite(p->payload_mass))
        return bad(err, "model.payload.mass", p->payload_mass, "must be >= 0");
    if (!(p->payload_inertia >= 0) || !std::isfinite(p->payload_inertia))
        return bad(err, "model.payload.inertia", p->payload_inertia, "must be >= 0");
    if (!(p->payload_offset >= 0) || !std::isfinite(p->payload_offset))
        return bad(err, "model.payload.offset", p->payload_offset, "must be >= 0");
    if (!std::isfinite(p->initial_angle)) return bad(err, "model.initial_angle", p->initial_angle, "must be finite");
    return 0;
}

/* The named choices (plane, dynamics, shapes, mesh) as indices, and the numbers of modes and gauges. */
static int check_choices(const flexarm_params_t *p, int *plane_out, int *dyn_out, int *shapes_out, char err[ERR_LEN])
{
    static const char *const plane_names[] = { "horizontal", "vertical" };
    static const char *const dynamics_names[] = { "nonlinear", "reduced", "linear" };
    static const char *const shape_names[] = { "cp", "bp", "cf", "pol", "cs-c" };
    static const char *const mesh_names[] = { "uniform", "nested" };
    int plane = lookup(p->plane, plane_names, 2), dyn = lookup(p->dynamics, dynamics_names, 3);
    int shapes = lookup(p->shapes, shape_names, 5), mesh = lookup(p->mesh, mesh_names, 2);
    if (plane < 0) return not_one_of(err, "model.plane", p->plane, "horizontal or vertical");
    if (dyn < 0) return not_one_of(err, "model.dynamics", p->dynamics, "nonlinear, reduced or linear");
    if (shapes < 0) return not_one_of(err, "model.shapes", p->shapes, "cp, bp, cf, pol or cs-c");
    if (mesh < 0) return not_one_of(err, "model.mesh", p->mesh, "uniform or nested");
    if (dyn == FLEXARM_LINEAR && plane == 1) {
        snprintf(err, ERR_LEN,
                 "flexarm: model.dynamics = linear: the low-speed model (7.1) has no gravity; "
                 "use model.plane = horizontal, or reduced/nonlinear dynamics");
        return -1;
    }
    int min_modes = shapes == FLEXARM_SHAPES_CSC ? 2 : 1;
    if (p->modes < min_modes || p->modes > FLEXARM_MAX_MODES) {
        snprintf(err, ERR_LEN, "flexarm: model.modes = %lld: must be in [%d, %d]%s", (long long)p->modes, min_modes,
                 FLEXARM_MAX_MODES, min_modes == 2 ? " (cs-c: one curvature per node, n + 1 for n elements)" : "");
        return -1;
    }
    if (p->gauges < 0 || p->gauges > FLEXARM_MAX_GAUGES) {
        snprintf(err, ERR_LEN, "flexarm: model.gauges = %lld: must be in [0, %d]", (long long)p->gauges,
                 FLEXARM_MAX_GAUGES);
        return -1;
    }
    if (p->gauges > 0 && !(p->beam_thickness > 0))
        return bad(err, "model.beam.thickness", p->beam_thickness, "must be > 0 with strain gauges (model.gauges > 0)");
    for (int g = 0; g < p->gauges; g++) {
        double x = p->gauge_position[g];
        if (!(x >= 0 && x <= p->beam_length)) {
            char key[40];
            snprintf(key, sizeof key, "model.gauge%d.position", g + 1);
            return bad(err, key, x, "must lie on the beam, in [0, model.beam.length]");
        }
    }
    *plane_out = plane;
    *dyn_out = dyn;
    *shapes_out = shapes;
    return 0;
}

/* The derived constants: sizes, the inertias, the mode shapes and their integrals, the gauges' curvatures. */
static int derive(flexarm_params_t *p, int plane, int dyn, int shapes, char err[ERR_LEN])
{
    flexarm_derived_t *d = &p->d;
    memset(d, 0, sizeof *d);
    d->nu = (int)p->modes;
    d->n = d->nu + 1;
    d->nx = 2 * d->n;
    d->shapes = shapes;
    d->dynamics = dyn;
    d->vertical = plane == 1;
    d->g = d->vertical ? FLEXARM_GRAVITY : 0;
    const double len = p->beam_length, rho = p->beam_density, mc = p->payload_mass, rc = p->payload_offset;
    d->it = p->hub_inertia + rho * len * len * len / 3 + p->payload_inertia + mc * (len + rc) * (len + rc);
    d->ip = p->payload_inertia + mc * rc * (len + rc);

    if (shapes == FLEXARM_SHAPES_CP || shapes == FLEXARM_SHAPES_BP || shapes == FLEXARM_SHAPES_CF) {
        const double rl3 = rho * len * len * len;
        eigenproblem_t ep = { shapes == FLEXARM_SHAPES_BP, 0, 0, 0, 0, 0 };
        if (shapes != FLEXARM_SHAPES_CF) { /* cf: the bare beam, whatever the payload */
            ep.mu1 = p->payload_inertia / rl3;
            ep.mu2 = mc / (rho * len);
            ep.mu4 = mc * rc / (rho * len * len);
            ep.mu5 = mc * rc * rc / rl3;
        }
        ep.mu3 = p->hub_inertia / rl3;
        if (eigenfunctions(p, ep, err)) return -1;
        integrate(p);
        normalise(p);
    } else if (shapes == FLEXARM_SHAPES_CSC) {
        splines(p);
    }
    integrate(p);
    for (int g = 0; g < p->gauges; g++) eval_shapes(p, p->gauge_position[g], NULL, NULL, d->gauge_ddphi[g]);
    if (linear_model(p, err)) return -1;
    return 0;
}

static void fill_model(model_t *m, flexarm_params_t *p)
{
    const flexarm_derived_t *d = &p->d;
    *m = model_t{};
    m->kind = "flexarm";
    m->nx = d->nx;
    m->nq = 1;
    m->nu = 1;
    m->nf = 1;
    m->joint_name[0] = "hub";
    m->force_name[0] = "tip_lateral";
    m->aux_name[FLEXARM_AUX_TIP_DEFLECTION] = "tip_deflection";
    m->aux_name[FLEXARM_AUX_TIP_VELOCITY] = "tip_velocity";
    static const char *const qf_name[FLEXARM_MAX_MODES] = { "q_f1", "q_f2", "q_f3", "q_f4",
                                                            "q_f5", "q_f6", "q_f7", "q_f8" };
    for (int i = 0; i < d->nu; i++) m->aux_name[FLEXARM_AUX_QF + i] = qf_name[i];
    m->actuation = RIG_COMMAND_T_MODE_TORQUE;
    m->params = p;
    m->derivative = model_derivative;
    m->jacobian = d->dynamics == FLEXARM_LINEAR ? model_jacobian : NULL; /* NULL: CVODE differences */
    m->output = model_output;
    m->modal_json = modal_json;
}

extern "C" int flexarm_init(model_t *m, flexarm_params_t *p, char err[ERR_LEN])
{
    int plane, dyn, shapes;
    if (check_physics(p, err) || check_choices(p, &plane, &dyn, &shapes, err)) return -1;
    if (derive(p, plane, dyn, shapes, err)) return -1;
    fill_model(m, p);
    /* start at rest in the static deflection, so the beam does not ring from t = 0 */
    m->x0[0] = p->initial_angle;
    if (flexarm_equilibrium(p, p->initial_angle, m->x0 + 1, NULL)) {
        snprintf(err, ERR_LEN, "flexarm: model.initial_angle = %g: no static deflection (gravity buckles the beam)",
                 p->initial_angle);
        return -1;
    }
    return 0;
}
