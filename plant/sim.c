#include "sim.h"
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#define SIM_MAX_NX 32
#define SIM_MAX_NU 8

struct sim {
    sim_model_t model;
    SUNContext ctx;
    void *cvode;
    N_Vector y;
    SUNMatrix a;
    SUNLinearSolver ls;
    double t;
    double u[SIM_MAX_NU];
    double x[SIM_MAX_NX];       /* copy of y for callers */
    char last_error[160];       /* CVODE's own words, kept for our messages instead of stderr */
};

static void keep_error(int code, const char *module, const char *function, char *msg, void *data)
{
    struct sim *s = data;
    snprintf(s->last_error, sizeof s->last_error, "%s: %s", function, msg);
}

static int rhs(realtype t, N_Vector y, N_Vector ydot, void *data)
{
    struct sim *s = data;
    s->model.derivative(s->model.params, N_VGetArrayPointer(y), s->u, N_VGetArrayPointer(ydot));
    return 0;
}

static int jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix j, void *data, N_Vector t1,
               N_Vector t2, N_Vector t3)
{
    struct sim *s = data;
    double a[SIM_MAX_NX * SIM_MAX_NX];
    int n = s->model.nx;
    s->model.jacobian(s->model.params, N_VGetArrayPointer(y), s->u, a);
    for (int r = 0; r < n; r++)
        for (int c = 0; c < n; c++) SM_ELEMENT_D(j, r, c) = a[r * n + c];
    return 0;
}

#define CHECK(call) do { int rc_ = (call); if (rc_ < 0) { \
    snprintf(err, errlen, "SUNDIALS: %s failed (%d) %s", #call, rc_, s->last_error); \
    sim_destroy(s); return NULL; } } while (0)

sim_t *sim_create(const sim_model_t *model, const double *x0, double rtol, double atol,
                  char *err, int errlen)
{
    if (model->nx > SIM_MAX_NX || model->nu > SIM_MAX_NU) {
        snprintf(err, errlen, "model too large (%d states, %d inputs)", model->nx, model->nu);
        return NULL;
    }
    struct sim *s = calloc(1, sizeof *s);
    if (!s) { snprintf(err, errlen, "out of memory"); return NULL; }
    s->model = *model;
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
    CHECK(CVodeSetJacFn(s->cvode, jac));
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

int sim_advance(sim_t *s, double t_end, const double *u, char *err, int errlen)
{
    if (memcmp(u, s->u, sizeof(double) * (size_t)s->model.nu) != 0) {
        memcpy(s->u, u, sizeof(double) * (size_t)s->model.nu);
        /* restart the multistep history at the input discontinuity */
        if (CVodeReInit(s->cvode, s->t, s->y) < 0) {
            snprintf(err, errlen, "SUNDIALS: CVodeReInit at t = %.6f s failed", s->t);
            return -1;
        }
    }
    if (t_end <= s->t) return 0;
    /* never step past t_end: the input may change there */
    CVodeSetStopTime(s->cvode, t_end);
    realtype reached = s->t;
    int rc = CVode(s->cvode, t_end, s->y, &reached, CV_NORMAL);
    if (rc < 0) {
        snprintf(err, errlen, "SUNDIALS: CVode from t = %.6f s to %.6f s failed (%d) %s", s->t, t_end,
                 rc, s->last_error);
        return -1;
    }
    s->t = t_end;
    memcpy(s->x, N_VGetArrayPointer(s->y), sizeof(double) * (size_t)s->model.nx);
    return 0;
}

double sim_time(const sim_t *s) { return s->t; }
const double *sim_state(const sim_t *s) { return s->x; }
long sim_steps(const sim_t *s)
{
    long n = 0;
    CVodeGetNumSteps(s->cvode, &n);
    return n;
}
