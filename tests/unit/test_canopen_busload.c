/* lib/canopen bus budget against practice.md's figures (computed by hand here), and the
 * decoding of SocketCAN error frames (pure: no socket needed). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include <linux/can/error.h>
#include "canopen/co_busload.h"
#include "canopen/co_socket.h"

static void frame_bits(void **unused)
{
    /* practice.md: SYNC 47-55 bits, 6-byte PDO 95-115, 8-byte frame 111-135 */
    assert_int_equal(co_frame_bits_nominal(0), 47);
    assert_int_equal(co_frame_bits_worst(0), 55);
    assert_int_equal(co_frame_bits_nominal(6), 95);
    assert_int_equal(co_frame_bits_worst(6), 115);
    assert_int_equal(co_frame_bits_nominal(8), 111);
    assert_int_equal(co_frame_bits_worst(8), 135);
    assert_int_equal(co_frame_bits_worst(1), 65); /* heartbeat: 55 + floor(41/4) = 65 */
}

static co_busload_t axes(unsigned n)
{
    co_busload_t b;
    co_busload_init(&b, 1000000);
    assert_int_equal(co_busload_add(&b, 0, 1, 1000), 0);     /* SYNC, 1 ms */
    assert_int_equal(co_busload_add(&b, 6, 2 * n, 1000), 0); /* RPDO + TPDO per axis */
    return b;
}

static void practice_figures(void **unused)
{
    char err[ERR_LEN];
    /* 3 axes: (47 + 6 x 95) / 1000 = 61.7 % nominal, (55 + 6 x 115) / 1000 = 74.5 % worst */
    co_busload_t b = axes(3);
    assert_float_equal(co_busload_nominal(&b), 0.617, 1e-12);
    assert_float_equal(co_busload_worst(&b), 0.745, 1e-12);
    assert_true(co_busload_nominal(&b) >= 0.615 && co_busload_worst(&b) <= 0.755); /* "62-75 %" */
    assert_int_equal(co_busload_check(&b, 0, err), 0);
    assert_float_equal(b.frames_per_s, 7000, 1e-9);
    /* 4 axes: (47 + 8 x 95) = 80.7 %, (55 + 8 x 115) = 97.5 %: "81-98 %", refused at 80 % */
    b = axes(4);
    assert_float_equal(co_busload_nominal(&b), 0.807, 1e-12);
    assert_float_equal(co_busload_worst(&b), 0.975, 1e-12);
    assert_int_equal(co_busload_check(&b, 0.80, err), -1);
    assert_string_equal(err,
                        "bus load 97.5 % (worst-case stuffing; 80.7 % nominal) at 1000 kbit/s exceeds the limit 80 %");
    assert_int_equal(co_busload_check(&b, 0.98, err), 0);
    /* heartbeats: 4 nodes every 100 ms add 4 x 65 bits x 10/s = 2600 bit/s = 0.26 % */
    assert_int_equal(co_busload_add(&b, 1, 4, 100000), 0);
    assert_float_equal(co_busload_worst(&b), 0.975 + 0.0026, 1e-12);
    /* at 500 kbit/s the same 3 axes are twice the load */
    b = axes(3);
    b.bitrate = 500000;
    assert_float_equal(co_busload_worst(&b), 1.49, 1e-12);
    assert_int_equal(co_busload_add(&b, 9, 1, 1000), -1);
    assert_int_equal(co_busload_add(&b, 8, 1, 0), -1);
}

static void error_frames(void **unused)
{
    struct can_frame f = { .can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF, .len = CAN_ERR_DLC };
    assert_int_equal(co_can_error(&f), CO_CAN_BUS_OFF);
    f.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
    assert_int_equal(co_can_error(&f), CO_CAN_RESTARTED);
    f.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
    f.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
    assert_int_equal(co_can_error(&f), CO_CAN_ERROR_PASSIVE);
    f.data[1] = CAN_ERR_CRTL_RX_WARNING;
    assert_int_equal(co_can_error(&f), CO_CAN_ERROR_WARNING);
    f.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
    assert_int_equal(co_can_error(&f), CO_CAN_RX_OVERFLOW);
    f.data[1] = CAN_ERR_CRTL_ACTIVE;
    assert_int_equal(co_can_error(&f), CO_CAN_ERROR_ACTIVE);
    f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL; /* bus-off is the most serious */
    assert_int_equal(co_can_error(&f), CO_CAN_BUS_OFF);
    f.can_id = CAN_ERR_FLAG | CAN_ERR_ACK;
    assert_int_equal(co_can_error(&f), CO_CAN_NO_ACK);
    f.can_id = 0x080;
    assert_int_equal(co_can_error(&f), CO_CAN_NO_ERROR);
    assert_string_equal(co_can_error_name(CO_CAN_BUS_OFF), "bus-off");
}

static void socket_errors_are_named(void **unused)
{
    /* no CAN in this kernel, or no such interface: either way a message naming the interface */
    co_socket_t s;
    char err[ERR_LEN];
    assert_int_equal(co_socket_open(&s, "nocan7", err), -1);
    assert_non_null(strstr(err, "CAN interface nocan7: "));
    assert_int_equal(s.fd, -1);
    assert_int_equal(co_socket_open(&s, "a-name-longer-than-ifnamsiz", err), -1);
    assert_non_null(strstr(err, "not a valid interface name"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(frame_bits),
        cmocka_unit_test(practice_figures),
        cmocka_unit_test(error_frames),
        cmocka_unit_test(socket_errors_are_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
