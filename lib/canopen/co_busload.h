/* co_busload.h - the bus budget of a configuration: bits per frame of classical CAN with 11-bit
 * identifiers, nominal 47 + 8n and worst case with bit stuffing 47 + 8n + floor((34 + 8n - 1)/4)
 * (the 34 + 8n bits from start of frame to CRC may be stuffed, one bit per four after the first),
 * i.e. 47..55 bits for a SYNC, 95..115 for a 6-byte PDO, 111..135 for 8 bytes. Frames are added
 * by rate; the load is their bits per second over the bitrate.
 *
 *   co_busload_t b; co_busload_init(&b, 1000000);
 *   co_busload_add(&b, 0, 1, 1000);                 // SYNC every 1 ms
 *   co_busload_add(&b, 6, 2 * axes, 1000);          // one RPDO + one TPDO per axis
 *   co_busload_add(&b, 1, axes, 100000);            // heartbeats every 100 ms
 *   if (co_busload_check(&b, 0.80, err)) fail(err); */
#ifndef HILRIG_CO_BUSLOAD_H
#define HILRIG_CO_BUSLOAD_H

#include "core/err.h"
#include <stdint.h>

unsigned co_frame_bits_nominal(unsigned data_bytes);
unsigned co_frame_bits_worst(unsigned data_bytes);

typedef struct {
    uint32_t bitrate; /* bit/s */
    double frames_per_s;
    double bits_per_s_nominal, bits_per_s_worst;
} co_busload_t;

void co_busload_init(co_busload_t *b, uint32_t bitrate);
/* COUNT frames of DATA_BYTES (0..8) every PERIOD_US. -1 on a length over 8 or a period of 0. */
int co_busload_add(co_busload_t *b, unsigned data_bytes, unsigned count, uint32_t period_us);
/* fractions of the bitrate (1.0 = 100 %) */
double co_busload_nominal(const co_busload_t *b);
double co_busload_worst(const co_busload_t *b);
/* 0 when the worst case is within LIMIT (a fraction; 0 = the default 0.80), else -1 and
 * "bus load 97.5 % (worst-case stuffing; 80.7 % nominal) at 1000 kbit/s exceeds the limit 80 %". */
int co_busload_check(const co_busload_t *b, double limit, char err[ERR_LEN]);

#endif
