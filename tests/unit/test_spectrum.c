/* lib/sim/spectrum.h against references written here: the FFT against the DFT's sum computed
 * term by term, the PSD's bands against the mean square of sines placed on and between bins,
 * Parseval, the mean removed, and the refusals (a length not a power of two, fewer than two
 * samples, no sampling period). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#define TESTING_SEED 0x5bec7c0ffee12345ull
#include "testing.h"
#include <math.h>
#include <string.h>
#include "sim/spectrum.h"

#define MAX_N 4096
static double re[MAX_N], im[MAX_N], psd[MAX_N / 2 + 1], x[MAX_N];

/* X[k] = sum_n x[n] exp(-2 pi i k n / N), term by term */
static void dft(const double *xr, const double *xi, size_t n, double *outr, double *outi)
{
    for (size_t k = 0; k < n; k++) {
        double sr = 0, si = 0;
        for (size_t m = 0; m < n; m++) {
            double a = -2 * M_PI * (double)((k * m) % n) / (double)n;
            sr += xr[m] * cos(a) - xi[m] * sin(a);
            si += xr[m] * sin(a) + xi[m] * cos(a);
        }
        outr[k] = sr, outi[k] = si;
    }
}

static void fft_equals_the_dft(void **unused)
{
    static double xr[1024], xi[1024], wr[1024], wi[1024];
    const size_t sizes[] = { 1, 2, 4, 8, 64, 1024 };
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        size_t n = sizes[s];
        for (size_t i = 0; i < n; i++) xr[i] = re[i] = uniform(-1, 1), xi[i] = im[i] = uniform(-1, 1);
        dft(xr, xi, n, wr, wi);
        assert_int_equal(spectrum_fft(re, im, n), 0);
        double worst = 0;
        for (size_t k = 0; k < n; k++) worst = fmax(worst, fmax(fabs(re[k] - wr[k]), fabs(im[k] - wi[k])));
        /* rounding grows as sqrt(N) log N at worst: 1e-12 of sqrt(N) at 1024 points is generous */
        if (!(worst < 1e-12 * sqrt((double)n) * 10)) fail_msg("N %zu: |FFT - DFT| %.3g", n, worst);
    }
}

static void fft_refuses_a_length_not_a_power_of_two(void **unused)
{
    re[0] = 1, re[1] = 2, re[2] = 3, im[0] = im[1] = im[2] = 0;
    assert_int_equal(spectrum_fft(re, im, 3), -1);
    assert_int_equal(spectrum_fft(re, im, 0), -1);
    assert_true(re[0] == 1 && re[1] == 2 && re[2] == 3); /* untouched */
    assert_int_equal(spectrum_length(0), 0);
    assert_int_equal(spectrum_length(1), 1);
    assert_int_equal(spectrum_length(5), 8);
    assert_int_equal(spectrum_length(8), 8);
    assert_int_equal(spectrum_length(6500), 8192);
    assert_int_equal(spectrum_length(SIZE_MAX), 0);
}

/* 1024 samples at 1024 Hz: the bins are 1 Hz apart, so a sine of a whole number of Hz falls on
 * one bin, with no leakage through a rectangular window: its band holds A^2 / 2, the other band
 * nothing (to rounding). */
static void sines_on_bins_land_in_their_bands(void **unused)
{
    const size_t n = 1024;
    const double dt = 1.0 / 1024, a_lo = 0.8, a_hi = 3.0;
    for (size_t i = 0; i < n; i++) {
        double t = (double)i * dt;
        x[i] = 5 + a_lo * sin(2 * M_PI * 3 * t + 0.3) + a_hi * sin(2 * M_PI * 100 * t + 1.1);
    }
    assert_int_equal(spectrum_psd(x, n, dt, SPECTRUM_RECT, re, im, psd), 1024);
    double lo = spectrum_band(psd, 1024, dt, 0.1, 10), hi = spectrum_band(psd, 1024, dt, 90, 110);
    assert_close(lo, a_lo * a_lo / 2, 1e-12, 1, "3 Hz band, mean square");
    assert_close(hi, a_hi * a_hi / 2, 1e-12, 1, "100 Hz band, mean square");
    assert_true(spectrum_band(psd, 1024, dt, 0, 0) < 1e-24); /* the offset 5 is removed */
    assert_true(spectrum_band(psd, 1024, dt, 11, 89) < 1e-24);
    /* both edges included: a band from 100 Hz to 100 Hz is the 100 Hz bin */
    assert_close(spectrum_band(psd, 1024, dt, 100, 100), a_hi * a_hi / 2, 1e-12, 1, "the 100 Hz bin alone");
}

/* Parseval: over all bins, the (rectangular) PSD's sum is the mean square about the mean, zero
 * padding or not (1500 samples padded to 2048). */
static void psd_sums_to_the_mean_square(void **unused)
{
    const size_t n = 1500;
    double mean = 0, ms = 0;
    for (size_t i = 0; i < n; i++) mean += (x[i] = uniform(-2, 3));
    mean /= (double)n;
    for (size_t i = 0; i < n; i++) ms += (x[i] - mean) * (x[i] - mean) / (double)n;
    const double dt = 1e-3;
    assert_int_equal(spectrum_psd(x, n, dt, SPECTRUM_RECT, re, im, psd), 2048);
    assert_close(spectrum_band(psd, 2048, dt, 0, 1e9), ms, 1e-12, 1, "sum of the PSD");
}

/* Between bins (1500 samples at 1 kHz padded to 2048: 100 Hz is bin 204.8) a sine leaks; the
 * Hann window keeps its mean square A^2 / 2 within a few bins (to 1 %), the rectangular one
 * spreads more of it outside +-5 Hz. */
static void hann_keeps_a_sine_between_bins_in_its_band(void **unused)
{
    const size_t n = 1500;
    const double dt = 1e-3, a = 2.0;
    for (size_t i = 0; i < n; i++) x[i] = a * sin(2 * M_PI * 100 * (double)i * dt);
    assert_int_equal(spectrum_psd(x, n, dt, SPECTRUM_HANN, re, im, psd), 2048);
    double hann = spectrum_band(psd, 2048, dt, 95, 105);
    assert_close(hann, a * a / 2, 0.01, 1, "Hann, 95-105 Hz");
    spectrum_psd(x, n, dt, SPECTRUM_RECT, re, im, psd);
    double rect = spectrum_band(psd, 2048, dt, 95, 105);
    print_message("a 100 Hz sine between bins: within 95-105 Hz %.5f (Hann), %.5f (rectangular) of %.5f\n", hann, rect,
                  a * a / 2);
    assert_true(fabs(rect - a * a / 2) > fabs(hann - a * a / 2));
}

static void psd_refuses_too_few_samples_or_no_period(void **unused)
{
    x[0] = 1, x[1] = 2;
    assert_int_equal(spectrum_psd(x, 1, 1e-3, SPECTRUM_RECT, re, im, psd), 0);
    assert_int_equal(spectrum_psd(x, 0, 1e-3, SPECTRUM_RECT, re, im, psd), 0);
    assert_int_equal(spectrum_psd(x, 2, 0, SPECTRUM_RECT, re, im, psd), 0);
    assert_int_equal(spectrum_psd(x, 2, NAN, SPECTRUM_HANN, re, im, psd), 0);
    assert_int_equal(spectrum_psd(x, 2, 1e-3, SPECTRUM_HANN, re, im, psd), 0); /* Hann: both weights 0 */
    assert_int_equal(spectrum_psd(x, 2, 1e-3, SPECTRUM_RECT, re, im, psd), 2);
    /* x - mean = -0.5, 0.5: X = 0, -1; the Nyquist bin counts once: |X|^2 DT / sum w^2 = 1e-3 / 2 */
    assert_true(psd[0] == 0);
    assert_close(psd[1], 0.5e-3, 1e-15, 0, "PSD at the Nyquist bin");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fft_equals_the_dft),
        cmocka_unit_test(fft_refuses_a_length_not_a_power_of_two),
        cmocka_unit_test(sines_on_bins_land_in_their_bands),
        cmocka_unit_test(psd_sums_to_the_mean_square),
        cmocka_unit_test(hann_keeps_a_sine_between_bins_in_its_band),
        cmocka_unit_test(psd_refuses_too_few_samples_or_no_period),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
