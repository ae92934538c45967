#include "sim/sim.h"
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#define MAX_ROOTS 16

struct sim {
    model_t *model;
    SUNContext ctx;
    void *cvode;
    N_Vector y;
    SUNMatrix a;
    SUNLinearSolver ls;
    double t;
    double u[MODEL_MAX_U], f[MODEL_MAX_F];
    double x[MODEL_MAX_X];                 /* copy of y for callers */
    double jac[MODEL_MAX_X * MODEL_MAX_X]; /* the model's Jacobian, row-major: each sim its own */
    long events;
    long steps_before, rhs_before; /* counters of the runs before the last restart */
    char last_error[160];          /* CVODE's own words, kept for our messages instead of stderr */
};

static void keep_error(int code, const char *module, const char *function, char *msg, void *data)
{
    struct sim *s = data;
    snprintf(s->last_error, sizeof s->last_error, "%s: %s", function, msg);
}

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *data)
{
    struct sim *s = data;
    s->model->derivative(s->model, N_VGetArrayPointer(y), s->u, s->f, N_VGetArrayPointer(ydot));
    return 0;
}

static int jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix j, void *data, N_Vector t1, N_Vector t2, N_Vector t3)
{
    struct sim *s = data;
    double *a = s->jac;
    int n = s->model->nx;
    s->model->jacobian(s->model, N_VGetArrayPointer(y), s->u, s->f, a);
    for (int r = 0; r < n; r++)
        for (int c = 0; c < n; c++) SM_ELEMENT_D(j, r, c) = a[r * n + c];
    return 0;
}

static int roots(realtype t, N_Vector y, realtype *g, void *data)
{
    struct sim *s = data;
    s->model->roots(s->model, N_VGetArrayPointer(y), g);
    return 0;
}

#define CHECK(call) \
    do { \
        int rc_ = (call); \
        if (rc_ < 0) { \
            snprintf(err, ERR_LEN, "SUNDIALS: %s failed (%d) %s", #call, rc_, s->last_error); \
            sim_destroy(s); \
            return NULL; \
        } \
    } while (0)

sim_t *sim_create(model_t *model, const double *x0, double rtol, double atol, char err[ERR_LEN])
{
    if (model->nx > MODEL_MAX_X || model->nu > MODEL_MAX_U || model->nf > MODEL_MAX_F || model->nroots > MAX_ROOTS) {
        snprintf(err, ERR_LEN, "model %s too large (%d states, %d inputs, %d forces, %d events)", model->kind,
                 model->nx, model->nu, model->nf, model->nroots);
        return NULL;
    }
    struct sim *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, ERR_LEN, "out of memory");
        return NULL;
    }
    s->model = model;
    CHECK(SUNContext_Create(NULL, &s->ctx));
    s->y = N_VNew_Serial(model->nx, s->ctx);
    if (!s->y) CHECK(-1);
    memcpy(N_VGetArrayPointer(s->y), x0, sizeof(double) * (size_t)model->nx);
    s->cvode = CVodeCreate(CV_BDF, s->ctx);
    if (!s->cvode) CHECK(-1);
    CHECK(CVodeSetErrHandlerFn(s->cvode, keep_error, s));
    CHECK(CVodeInit(s->cvode, rhs, 0.0, s->y));
    CHECK(CVodeSetUserData(s->cvode, s));
    CHECK(CVodeSStolerances(s->cvode, rtol, atol));
    s->a = SUNDenseMatrix(model->nx, model->nx, s->ctx);
    s->ls = SUNLinSol_Dense(s->y, s->a, s->ctx);
    if (!s->a || !s->ls) CHECK(-1);
    CHECK(CVodeSetLinearSolver(s->cvode, s->ls, s->a));
    if (model->jacobian) CHECK(CVodeSetJacFn(s->cvode, jac));
    if (model->nroots > 0) CHECK(CVodeRootInit(s->cvode, model->nroots, roots));
    CHECK(CVodeSetMaxNumSteps(s->cvode, 100000));
    memcpy(s->x, x0, sizeof(double) * (size_t)model->nx);
    return s;
}

void sim_destroy(sim_t *s)
{
    if (!s) return;
    if (s->cvode) CVodeFree(&s->cvode);
    if (s->ls) SUNLinSolFree(s->ls);
    if (s->a) SUNMatDestroy(s->a);
    if (s->y) N_VDestroy(s->y);
    if (s->ctx) SUNContext_Free(&s->ctx);
    free(s);
}

static long count_steps(void *cvode)
{
    long n = 0;
    CVodeGetNumSteps(cvode, &n);
    return n;
}

static long count_rhs(void *cvode)
{
    long n = 0, lin = 0;
    CVodeGetNumRhsEvals(cvode, &n);
    CVodeGetNumLinRhsEvals(cvode, &lin); /* difference-quotient Jacobians cost these */
    return n + lin;
}

static int restart(struct sim *s, char err[ERR_LEN])
{
    s->steps_before += count_steps(s->cvode); /* CVodeReInit zeroes CVODE's counters */
    s->rhs_before += count_rhs(s->cvode);
    if (CVodeReInit(s->cvode, s->t, s->y) < 0) {
        snprintf(err, ERR_LEN, "SUNDIALS: CVodeReInit at t = %.6f s failed: %s", s->t, s->last_error);
        return -1;
    }
    return 0;
}

int sim_advance(sim_t *s, double t_end, const double *u, const double *f, char err[ERR_LEN])
{
    const model_t *m = s->model;
    bool changed = memcmp(u, s->u, sizeof(double) * (size_t)m->nu) != 0 ||
                   (f && memcmp(f, s->f, sizeof(double) * (size_t)m->nf) != 0);
    if (changed) {
        memcpy(s->u, u, sizeof(double) * (size_t)m->nu);
        if (f) memcpy(s->f, f, sizeof(double) * (size_t)m->nf);
        if (restart(s, err)) return -1;
    }
    while (t_end > s->t) {
        CVodeSetStopTime(s->cvode, t_end); /* never step past t_end: the input may change there */
        realtype reached = s->t;
        int rc = CVode(s->cvode, t_end, s->y, &reached, CV_NORMAL);
        if (rc < 0) {
            snprintf(err, ERR_LEN, "SUNDIALS: CVode from t = %.6f s to %.6f s failed (%d) %s", s->t, t_end, rc,
                     s->last_error);
            return -1;
        }
        s->t = rc == CV_ROOT_RETURN ? reached : t_end;
        if (rc == CV_ROOT_RETURN) { /* an event: let the model switch regime, then restart */
            int crossed[MAX_ROOTS];
            CVodeGetRootInfo(s->cvode, crossed);
            s->model->on_root(s->model, N_VGetArrayPointer(s->y), crossed);
            s->events++;
            if (restart(s, err)) return -1;
        }
    }
    memcpy(s->x, N_VGetArrayPointer(s->y), sizeof(double) * (size_t)m->nx);
    return 0;
}

double sim_time(const sim_t *s) { return s->t; }
const double *sim_state(const sim_t *s) { return s->x; }
long sim_events(const sim_t *s) { return s->events; }

long sim_steps(const sim_t *s) { return s->steps_before + count_steps(s->cvode); }
long sim_rhs_evals(const sim_t *s) { return s->rhs_before + count_rhs(s->cvode); }
