/* co_udpmc.h - CAN frames in the datagrams of python-can's `udp_multicast` interface: one
 * msgpack map per frame, the keys of can.Message (python-can 4.x, can/interfaces/udp_multicast/
 * utils.py), so that python-can's tools and the `canopen` package share a bus with the rig:
 *
 *   {"timestamp": float, "arbitration_id": int, "is_extended_id": bool, "is_remote_frame": bool,
 *    "is_error_frame": bool, "channel": nil, "dlc": int, "data": bin, "is_fd": bool,
 *    "bitrate_switch": bool, "error_state_indicator": bool}
 *
 * Encoding writes those eleven keys in that order, each in msgpack's shortest form (what
 * msgpack.packb gives for the same can.Message). Decoding takes any msgpack spelling of them and
 * validates the whole datagram before a field reaches the frame: a map of at most 16 known keys,
 * none twice, each of its type (a timestamp int or float, a channel nil, int or string), nothing
 * after the map; missing keys take can.Message's defaults (is_extended_id true, dlc = the data's
 * length); an identifier within its 11 or 29 bits, dlc 0..8 and equal to the data's length (a
 * remote frame: no data); CAN FD refused (classical CAN only). An error frame maps to
 * CAN_ERR_FLAG | arbitration_id, as python-can's socketcan interface reads one. */
#ifndef HILRIG_CO_UDPMC_H
#define HILRIG_CO_UDPMC_H

#include <stddef.h>
#include <stdint.h>
#include <linux/can.h>

/* python-can's UdpMulticastBus defaults (IPv4): group and port */
#define CO_UDPMC_DEFAULT_GROUP "239.74.163.2"
#define CO_UDPMC_DEFAULT_PORT 43113
#define CO_UDPMC_MAX_DATAGRAM 512 /* an encoded frame takes ~190 bytes; longer ones are refused */

/* Encodes F stamped TIMESTAMP_S (seconds, the sender's clock) into BUF; returns its length
 * (at most CO_UDPMC_MAX_DATAGRAM), or 0 when F is no classical frame (len > 8). */
size_t co_udpmc_encode(const struct can_frame *f, double timestamp_s, uint8_t *buf, size_t cap);

/* Decodes one datagram. NULL with *F filled, or the reason it is refused (a constant string,
 * e.g. "unknown key", "dlc differs from the data's length"). */
const char *co_udpmc_decode(const uint8_t *buf, size_t len, struct can_frame *f);

#endif
