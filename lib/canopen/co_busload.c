/* co_busload.c - frame bit counts and bus load. */
#include "canopen/co_busload.h"

#include <stdio.h>

/* SOF 1, id 11, RTR 1, IDE 1, r0 1, DLC 4, data 8n, CRC 15: 34 + 8n bits that may be stuffed;
 * then CRC delimiter 1, ACK 2, EOF 7, intermission 3 */
unsigned co_frame_bits_nominal(unsigned n) { return 47 + 8 * n; }
unsigned co_frame_bits_worst(unsigned n) { return 47 + 8 * n + (34 + 8 * n - 1) / 4; }

void co_busload_init(co_busload_t *b, uint32_t bitrate) { *b = (co_busload_t){ .bitrate = bitrate }; }

int co_busload_add(co_busload_t *b, unsigned data_bytes, unsigned count, uint32_t period_us)
{
    if (data_bytes > 8 || period_us == 0) return -1;
    double per_s = count * 1e6 / period_us;
    b->frames_per_s += per_s;
    b->bits_per_s_nominal += per_s * co_frame_bits_nominal(data_bytes);
    b->bits_per_s_worst += per_s * co_frame_bits_worst(data_bytes);
    return 0;
}

double co_busload_nominal(const co_busload_t *b) { return b->bitrate ? b->bits_per_s_nominal / b->bitrate : 1e9; }
double co_busload_worst(const co_busload_t *b) { return b->bitrate ? b->bits_per_s_worst / b->bitrate : 1e9; }

int co_busload_check(const co_busload_t *b, double limit, char err[ERR_LEN])
{
    if (limit <= 0) limit = 0.80;
    if (!b->bitrate) {
        snprintf(err, ERR_LEN, "bus load: bitrate 0");
        return -1;
    }
    double worst = co_busload_worst(b);
    if (worst <= limit) return 0;
    snprintf(err, ERR_LEN,
             "bus load %.1f %% (worst-case stuffing; %.1f %% nominal) at %u kbit/s exceeds the limit %.0f %%",
             100 * worst, 100 * co_busload_nominal(b), b->bitrate / 1000, 100 * limit);
    return -1;
}
