/* rttg_testing.h - the RTTG's parameters spelled out, for the RTTG and co-manipulation tests. */
#ifndef HILRIG_RTTG_TESTING_H
#define HILRIG_RTTG_TESTING_H

#include <string.h>
#include "laws/rttg.h"

static inline rttg_params_t rttg_test_params(double f_th, double f_th_minus, double v0, double er, double ef, double fc)
{
    rttg_params_t p;
    memset(&p, 0, sizeof p);
    p.f_th = f_th;
    p.f_th_minus = f_th_minus;
    p.V0 = v0;
    p.eps_rise = er;
    p.eps_fall = ef;
    p.filter_hz = fc;
    return p;
}

#endif
