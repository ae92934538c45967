/* spectrum.h - the power spectral density of a uniformly sampled signal, by a radix-2 FFT of its
 * own, and the mean square in a frequency band: how much of a joint's acceleration is the
 * intended motion (a few Hz) and how much a buzz (the 100 Hz of a stepped stream), for
 * rig-scansummary. Caller-owned buffers, nothing allocated. */
#ifndef HILRIG_SPECTRUM_H
#define HILRIG_SPECTRUM_H

#include <stddef.h>

typedef enum {
    SPECTRUM_RECT, /* no taper: the samples as they are */
    SPECTRUM_HANN  /* w[n] = 0.5 - 0.5 cos(2 pi n / (N - 1)), numpy.hanning's */
} spectrum_window_t;

/* The FFT length for N samples, which are zero-padded to it: the smallest power of two >= N
 * (0 when N is 0 or that power does not fit in a size_t). */
size_t spectrum_length(size_t n);

/* In place, the DFT X[k] = sum_n x[n] exp(-2 pi i k n / N) of RE + i IM, N a power of two
 * (iterative Cooley-Tukey, bit-reversed order first). Returns 0, or -1 when N is not a power
 * of two (RE, IM untouched). */
int spectrum_fft(double *re, double *im, size_t n);

/* The one-sided PSD of X[0..N-1], one sample every DT s: the mean removed (it falls in the 0 Hz
 * bin, and would leak into the lowest ones), windowed by W, zero-padded to NFFT =
 * spectrum_length(N). PSD[k], k = 0 .. NFFT/2, is at f = k / (NFFT DT), in x's unit^2 / Hz,
 * scaled so that the sum of PSD[k] / (NFFT DT) over all k is the windowed signal's mean square
 * (sum (w x)^2 / sum w^2): the sum over a band is that band's share of it. RE, IM: NFFT doubles
 * each, scratch; PSD: NFFT/2 + 1 doubles. Returns NFFT, or 0 when N < 2, DT <= 0 or the window
 * leaves nothing (Hann over 2 samples). */
size_t spectrum_psd(const double *x, size_t n, double dt, spectrum_window_t w, double *re, double *im, double *psd);

/* The mean square in [F_LO, F_HI] Hz of a PSD from spectrum_psd (NFFT, DT as given there): the
 * bins whose frequency lies in the band, both edges included, summed and times the bin width. */
double spectrum_band(const double *psd, size_t nfft, double dt, double f_lo, double f_hi);

#endif
