#include "sim/spectrum.h"
#include <math.h>
#include <stdint.h>

size_t spectrum_length(size_t n)
{
    if (n == 0) return 0;
    size_t p = 1;
    while (p < n) {
        if (p > SIZE_MAX / 2) return 0;
        p <<= 1;
    }
    return p;
}

static void swap(double *a, double *b)
{
    double t = *a;
    *a = *b, *b = t;
}

int spectrum_fft(double *re, double *im, size_t n)
{
    if (n == 0 || (n & (n - 1))) return -1;
    for (size_t i = 1, j = 0; i < n; i++) { /* bit-reversed order: j is i with its bits reversed */
        size_t bit = n >> 1;
        for (; j & bit; bit >>= 1) j ^= bit;
        j |= bit;
        if (i < j) swap(&re[i], &re[j]), swap(&im[i], &im[j]);
    }
    for (size_t len = 2; len <= n; len <<= 1) {
        size_t half = len / 2;
        for (size_t k = 0; k < half; k++) {
            /* each twiddle from cos and sin directly: a recurrence would drift over 2^20 points */
            double a = -2 * M_PI * (double)k / (double)len, wr = cos(a), wi = sin(a);
            for (size_t s = k; s < n; s += len) {
                size_t t = s + half;
                double xr = re[t] * wr - im[t] * wi, xi = re[t] * wi + im[t] * wr;
                re[t] = re[s] - xr, im[t] = im[s] - xi;
                re[s] += xr, im[s] += xi;
            }
        }
    }
    return 0;
}

size_t spectrum_psd(const double *x, size_t n, double dt, spectrum_window_t w, double *re, double *im, double *psd)
{
    size_t nfft = spectrum_length(n);
    if (n < 2 || !(dt > 0) || !nfft) return 0;
    double mean = 0, w2 = 0;
    for (size_t i = 0; i < n; i++) mean += x[i];
    mean /= (double)n;
    for (size_t i = 0; i < nfft; i++) {
        double wi = i >= n ? 0 : w == SPECTRUM_HANN ? 0.5 - 0.5 * cos(2 * M_PI * (double)i / (double)(n - 1)) : 1;
        re[i] = i < n ? (x[i] - mean) * wi : 0;
        im[i] = 0;
        w2 += wi * wi;
    }
    if (!(w2 > 0)) return 0; /* Hann over 2 samples: nothing left */
    spectrum_fft(re, im, nfft);
    /* sum over all NFFT bins of |X|^2 = NFFT sum (w x)^2 (Parseval), so |X|^2 DT / sum w^2 summed
     * times the bin width 1 / (NFFT DT) is the mean square; folded onto k <= NFFT/2 the bins other
     * than 0 and NFFT/2 count twice */
    double scale = dt / w2;
    for (size_t k = 0; k <= nfft / 2; k++)
        psd[k] = (k == 0 || k == nfft / 2 ? 1 : 2) * (re[k] * re[k] + im[k] * im[k]) * scale;
    return nfft;
}

double spectrum_band(const double *psd, size_t nfft, double dt, double f_lo, double f_hi)
{
    double df = 1 / ((double)nfft * dt), sum = 0;
    for (size_t k = 0; k <= nfft / 2; k++) {
        double f = (double)k * df;
        if (f >= f_lo && f <= f_hi) sum += psd[k];
    }
    return sum * df;
}
