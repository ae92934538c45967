/* rig-modal: the linear picture of a rig's model, as one JSON object on stdout.
 *   rig-modal --config FILE [--set KEY=VALUE ...]
 * About the model's initial state x0 with the inputs u0 that hold it best (least squares: exact
 * where x0 is an equilibrium the actuators can hold; the residual says how far it is) and zero
 * external force: A = df/dx, B_u = df/du, B_f = df/df by central differences, the eigenvalues
 * of A, the natural frequencies of its oscillatory pairs (rigid and real modes left out), and
 * whatever the model adds (modal_json: e.g. the flexarm's alpha_c, exo2's A~ and H~). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "rig/cli.h"
#include "sim/linalg.h"

#define NX MODEL_MAX_X

static void f_at(const model_t *m, const double *x, const double *u, const double *f, double *dx)
{
    m->derivative(m, x, u, f, dx);
}

/* Column j of d(dx)/dv where v is x, u or f (WHICH 0, 1, 2), into out[row * cols + j]. */
static void difference(const model_t *m, const double *x, const double *u, const double *f, int which, int cols,
                       double *out)
{
    double xp[NX], up[MODEL_MAX_U], fp[MODEL_MAX_F], dp[NX], dm[NX];
    for (int j = 0; j < cols; j++) {
        memcpy(xp, x, sizeof xp);
        memcpy(up, u, sizeof up);
        memcpy(fp, f, sizeof fp);
        double *v = which == 0 ? xp : which == 1 ? up : fp;
        double h = 1e-6 * fmax(1.0, fabs(v[j])), v0 = v[j];
        v[j] = v0 + h;
        f_at(m, xp, up, fp, dp);
        v[j] = v0 - h;
        f_at(m, xp, up, fp, dm);
        for (int r = 0; r < m->nx; r++) out[r * cols + j] = (dp[r] - dm[r]) / (2 * h);
    }
}

static void print_matrix(const char *name, int rows, int cols, const double *a)
{
    printf(",\"%s\":[", name);
    for (int r = 0; r < rows; r++) {
        printf("%s[", r ? "," : "");
        for (int c = 0; c < cols; c++) printf("%s%.10g", c ? "," : "", a[r * cols + c]);
        printf("]");
    }
    printf("]");
}

static void print_vector(const char *name, int n, const double *v)
{
    printf(",\"%s\":[", name);
    for (int i = 0; i < n; i++) printf("%s%.10g", i ? "," : "", v[i]);
    printf("]");
}

static void print_names(const char *name, int n, const char *const *names)
{
    printf(",\"%s\":[", name);
    for (int i = 0; i < n; i++) printf("%s\"%s\"", i ? "," : "", names[i] ? names[i] : "");
    printf("]");
}

static int by_value(const void *a, const void *b)
{
    double d = *(const double *)a - *(const double *)b;
    return (d > 0) - (d < 0);
}

int main(int argc, char **argv)
{
    static rig_config_t cfg;
    cli_t cli;
    const cli_spec_t spec = { "rig-modal",
                              "Prints the linearised model, its modes and the model's own analysis as JSON.", NULL,
                              NULL };
    cli_parse(&cli, &spec, argc, argv, &cfg);
    const model_t *m = &cfg.model.model;
    int nx = m->nx, nu = m->nu, nf = m->nf;
    double x0[NX], u0[MODEL_MAX_U] = { 0 }, f0[MODEL_MAX_F] = { 0 }, dx[NX];
    memcpy(x0, m->x0, sizeof x0);

    /* f is affine in u for every model here: u0 = argmin |f(x0, 0) + B_u u| */
    static double a[NX * NX], bu[NX * MODEL_MAX_U], bf[NX * MODEL_MAX_F];
    difference(m, x0, u0, f0, 1, nu, bu);
    f_at(m, x0, u0, f0, dx);
    double minus[NX];
    for (int r = 0; r < nx; r++) minus[r] = -dx[r];
    if (nu > 0 && linalg_solve(nx, nu, bu, minus, u0)) memset(u0, 0, sizeof u0);
    f_at(m, x0, u0, f0, dx);
    double residual = 0;
    for (int r = 0; r < nx; r++) residual = fmax(residual, fabs(dx[r]));

    difference(m, x0, u0, f0, 0, nx, a);
    difference(m, x0, u0, f0, 1, nu, bu);
    difference(m, x0, u0, f0, 2, nf, bf);
    static double re[NX], im[NX], freq[NX], zeta[NX], real[NX];
    if (linalg_eigenvalues(nx, a, re, im)) {
        fprintf(stderr, "rig-modal: eigenvalues did not converge\n");
        return 1;
    }
    int nfreq = 0, nreal = 0;
    double scale = 0;
    for (int i = 0; i < nx; i++) scale = fmax(scale, hypot(re[i], im[i]));
    for (int i = 0; i < nx; i++) {
        double mag = hypot(re[i], im[i]);
        if (mag <= 1e-9 * fmax(1, scale)) continue;   /* rigid: left out */
        if (im[i] > 1e-12 * mag) freq[nfreq++] = mag; /* one of each pair */
        else if (fabs(im[i]) <= 1e-12 * mag) real[nreal++] = re[i];
    }
    qsort(freq, (size_t)nfreq, sizeof freq[0], by_value);
    qsort(real, (size_t)nreal, sizeof real[0], by_value);
    for (int i = 0; i < nfreq; i++) { /* damping ratio of each pair, matched by magnitude */
        zeta[i] = NAN;
        for (int j = 0; j < nx; j++)
            if (im[j] > 0 && fabs(hypot(re[j], im[j]) - freq[i]) <= 1e-12 * freq[i]) zeta[i] = -re[j] / freq[i];
        freq[i] /= 2 * M_PI;
    }

    printf("{\"rig\":\"%s\",\"model\":\"%s\"", cfg.name, m->kind);
    print_names("joints", m->nq, m->joint_name);
    print_names("forces", nf, m->force_name);
    print_vector("x0", nx, x0);
    print_vector("u0", nu, u0);
    printf(",\"equilibrium_residual\":%.3g", residual);
    print_vector("frequencies_hz", nfreq, freq);
    print_vector("damping_ratios", nfreq, zeta);
    print_vector("real_eigenvalues", nreal, real);
    print_matrix("A", nx, nx, a);
    print_matrix("B_u", nx, nu, bu);
    print_matrix("B_f", nx, nf, bf);
    if (m->modal_json) m->modal_json(m, stdout);
    printf("}\n");
    return 0;
}
