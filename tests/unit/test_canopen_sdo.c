/* lib/canopen object dictionary, SDO client and server paired in memory: expedited download and
 * upload of 8/16/32-bit values checked byte by byte against CiA 301's frame layout, every abort
 * path, the client's timeout, and its error messages. Segmented transfers and byte objects:
 * test_canopen_sdo_segmented.c. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "canopen/co_sdo_client.h"
#include "canopen/co_sdo_server.h"

#define NODE 5

static int8_t mode = 8;
static uint16_t controlword, statusword = 0x0250;
static uint32_t counter_value = 0x12345678u, secret;
static int32_t target;
static uint8_t refused_value;

static uint32_t refuse_odd(void *ctx, const co_od_entry_t *e, uint32_t v)
{
    (void)ctx;
    (void)e;
    return (v & 1) ? CO_SDO_ABORT_STATE : 0;
}

static co_od_entry_t entries[] = {
    CO_OD_RANGE(0x6060, 0, CO_OD_RW, &mode, 8, 10),
    CO_OD_VAR(0x6040, 0, CO_OD_RW, &controlword),
    CO_OD_VAR(0x6041, 0, CO_OD_R, &statusword),
    CO_OD_VAR(0x2000, 1, CO_OD_RW, &counter_value),
    CO_OD_VAR(0x2000, 2, CO_OD_W, &secret),
    CO_OD_RANGE(0x607A, 0, CO_OD_RW, &target, -1000, 1000),
    { .index = 0x2001, .subindex = 0, .size = 1, .flags = CO_OD_RW, .data = &refused_value, .on_write = refuse_odd },
};
static co_od_t od = { entries, sizeof entries / sizeof entries[0] };

static co_sdo_server_t server;
static co_sdo_client_t client;
static co_txq_t to_server, to_client;

static int setup(void **unused)
{
    co_sdo_server_init(&server, NODE, &od);
    co_sdo_client_init(&client, NODE, 50000);
    co_txq_clear(&to_server);
    co_txq_clear(&to_client);
    return 0;
}

static void expect_frame(const struct can_frame *f, uint32_t cob, const uint8_t d[8])
{
    assert_int_equal(f->can_id, cob);
    assert_int_equal(f->len, 8);
    assert_memory_equal(f->data, d, 8);
}

/* one round trip: the client's frames to the server, the server's answers (the first checked
 * against ANSWER unless NULL) to the client */
static co_sdo_status_t exchange_expect(const uint8_t *answer)
{
    for (unsigned i = 0; i < to_server.count; i++) co_sdo_server_receive(&server, &to_server.frame[i], &to_client);
    co_txq_clear(&to_server);
    if (answer) expect_frame(&to_client.frame[0], CO_COB_SDO_TX + NODE, answer);
    for (unsigned i = 0; i < to_client.count; i++) co_sdo_client_receive(&client, &to_client.frame[i]);
    co_txq_clear(&to_client);
    return co_sdo_client_process(&client, 1000, &to_server);
}

static co_sdo_status_t exchange(void) { return exchange_expect(NULL); }

static void download_8_16_32(void **unused)
{
    /* CiA 301: initiate download, expedited, size indicated: 0x2F (1 byte), 0x2B (2), 0x23 (4) */
    assert_int_equal(co_sdo_client_download(&client, 0x6060, 0, 9, 1, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, (const uint8_t[8]){ 0x2F, 0x60, 0x60, 0x00, 0x09, 0, 0, 0 });
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(mode, 9);

    assert_int_equal(co_sdo_client_download(&client, 0x6040, 0, 0x000F, 2, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, (const uint8_t[8]){ 0x2B, 0x40, 0x60, 0x00, 0x0F, 0x00, 0, 0 });
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(controlword, 0x000F);

    assert_int_equal(co_sdo_client_download(&client, 0x2000, 1, 0xCAFEF00Du, 4, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, (const uint8_t[8]){ 0x23, 0x00, 0x20, 0x01, 0x0D, 0xF0, 0xFE, 0xCA });
    assert_int_equal(exchange_expect((const uint8_t[8]){ 0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0 }), CO_SDO_DONE);
    assert_int_equal(counter_value, 0xCAFEF00Du);

    /* signed 32-bit within range, as two's complement */
    assert_int_equal(co_sdo_client_download(&client, 0x607A, 0, (uint32_t)-1000, 4, &to_server), 0);
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(target, -1000);
    assert_int_equal(server.requests, 4);
    assert_int_equal(server.aborts, 0);
}

static void upload_8_16_32(void **unused)
{
    mode = 10;
    counter_value = 0x12345678u;
    /* answers: 0x4F (1 byte), 0x4B (2), 0x43 (4) */
    assert_int_equal(co_sdo_client_upload(&client, 0x6060, 0, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, (const uint8_t[8]){ 0x40, 0x60, 0x60, 0x00, 0, 0, 0, 0 });
    assert_int_equal(exchange_expect((const uint8_t[8]){ 0x4F, 0x60, 0x60, 0x00, 10, 0, 0, 0 }), CO_SDO_DONE);
    assert_int_equal(client.value, 10);
    assert_int_equal(client.size, 1);

    assert_int_equal(co_sdo_client_upload(&client, 0x6041, 0, &to_server), 0);
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(client.value, 0x0250);
    assert_int_equal(client.size, 2);

    assert_int_equal(co_sdo_client_upload(&client, 0x2000, 1, &to_server), 0);
    assert_int_equal(exchange_expect((const uint8_t[8]){ 0x43, 0x00, 0x20, 0x01, 0x78, 0x56, 0x34, 0x12 }),
                     CO_SDO_DONE);
    assert_int_equal(client.value, 0x12345678u);
    assert_int_equal(client.size, 4);
}

/* a download that must fail with ABORT and leave the variable as it was */
static void expect_download_abort(uint16_t index, uint8_t sub, uint32_t value, unsigned size, uint32_t abort,
                                  const void *var, size_t var_size)
{
    uint8_t before[4];
    if (var) memcpy(before, var, var_size);
    assert_int_equal(co_sdo_client_download(&client, index, sub, value, size, &to_server), 0);
    assert_int_equal(exchange(), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, abort);
    assert_int_equal(server.last_abort, abort);
    if (var) assert_memory_equal(var, before, var_size);
    assert_non_null(strstr(client.error, co_sdo_abort_name(abort)));
}

static void every_abort(void **unused)
{
    mode = 8;
    expect_download_abort(0x3000, 0, 1, 1, CO_SDO_ABORT_NO_OBJECT, NULL, 0);
    expect_download_abort(0x2000, 9, 1, 1, CO_SDO_ABORT_NO_SUBINDEX, NULL, 0);
    expect_download_abort(0x6041, 0, 1, 2, CO_SDO_ABORT_READ_ONLY, &statusword, 2);
    expect_download_abort(0x6060, 0, 9, 2, CO_SDO_ABORT_LENGTH, &mode, 1); /* 2 bytes to int8 */
    expect_download_abort(0x6040, 0, 7, 4, CO_SDO_ABORT_LENGTH, &controlword, 2);
    expect_download_abort(0x6060, 0, 11, 1, CO_SDO_ABORT_RANGE, &mode, 1);
    expect_download_abort(0x6060, 0, 0xF9, 1, CO_SDO_ABORT_RANGE, &mode, 1); /* -7 */
    expect_download_abort(0x607A, 0, 1001, 4, CO_SDO_ABORT_RANGE, &target, 4);
    expect_download_abort(0x2001, 0, 3, 1, CO_SDO_ABORT_STATE, &refused_value, 1); /* callback */
    assert_string_equal(
        client.error, "node 5: SDO download 0x2001:00 (manufacturer-specific object): aborted by the drive: 0x08000022 "
                      "(data cannot be transferred because of the present device state)");
    assert_int_equal(co_sdo_client_download(&client, 0x2001, 0, 4, 1, &to_server), 0); /* even: fine */
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(refused_value, 4);

    /* read of a write-only object */
    assert_int_equal(co_sdo_client_upload(&client, 0x2000, 2, &to_server), 0);
    assert_int_equal(exchange(), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_WRITE_ONLY);
    /* unknown command specifier (7), block download (6): 0x05040001; a segmented download of 20
     * bytes into an int8: 0x06070012 at once (test_canopen_sdo_segmented.c has the rest) */
    const uint8_t bad_cs[8] = { 0xE0, 0x60, 0x60, 0 }, block[8] = { 0xC2, 0x60, 0x60, 0, 20, 0, 0, 0 },
                  segmented[8] = { 0x21, 0x60, 0x60, 0, 20, 0, 0, 0 };
    const uint8_t *requests[] = { bad_cs, block, segmented };
    const uint32_t codes[] = { CO_SDO_ABORT_COMMAND, CO_SDO_ABORT_COMMAND, CO_SDO_ABORT_TOO_LONG };
    for (int k = 0; k < 3; k++) {
        co_txq_clear(&to_client);
        struct can_frame f = { .can_id = 0x605, .len = 8 };
        memcpy(f.data, requests[k], 8);
        assert_true(co_sdo_server_receive(&server, &f, &to_client));
        assert_int_equal(to_client.count, 1);
        assert_int_equal(to_client.frame[0].data[0], 0x80);
        assert_int_equal(co_get_u32(to_client.frame[0].data + 4), codes[k]);
    }
    /* a short request is malformed: not answered, counted */
    co_txq_clear(&to_client);
    struct can_frame shortf = { .can_id = 0x605, .len = 4, .data = { 0x2F, 0x60, 0x60, 0 } };
    uint32_t before = server.malformed;
    assert_true(co_sdo_server_receive(&server, &shortf, &to_client));
    assert_int_equal(to_client.count, 0);
    assert_int_equal(server.malformed, before + 1);
    /* another node's request is not ours */
    struct can_frame other = { .can_id = 0x606, .len = 8, .data = { 0x40, 0x60, 0x60 } };
    assert_false(co_sdo_server_receive(&server, &other, &to_client));
}

static void size_not_indicated(void **unused)
{
    /* expedited with s = 0 (0x22): the server takes the entry's size from the 4 data bytes */
    struct can_frame f = { .can_id = 0x605, .len = 8, .data = { 0x22, 0x40, 0x60, 0x00, 0x06, 0x00, 0xAA, 0xBB } };
    co_txq_clear(&to_client);
    co_sdo_server_receive(&server, &f, &to_client);
    assert_int_equal(to_client.frame[0].data[0], 0x60);
    assert_int_equal(controlword, 0x0006);
}

static void timeout_and_busy(void **unused)
{
    assert_int_equal(co_sdo_client_upload(&client, 0x6041, 0, &to_server), 0);
    co_txq_clear(&to_server);                                                   /* the request is lost */
    assert_int_equal(co_sdo_client_upload(&client, 0x6040, 0, &to_server), -1); /* busy */
    assert_non_null(strstr(client.error, "in progress"));
    for (int t = 1000; t < 50000; t += 1000)
        assert_int_equal(co_sdo_client_process(&client, 1000, &to_server), CO_SDO_BUSY);
    assert_int_equal(to_server.count, 0);
    assert_int_equal(co_sdo_client_process(&client, 1000, &to_server), CO_SDO_FAILED); /* at 50 ms */
    assert_int_equal(client.abort_code, CO_SDO_ABORT_TIMEOUT);
    assert_int_equal(to_server.count, 1); /* the client tells the server */
    expect_frame(&to_server.frame[0], 0x605, (const uint8_t[8]){ 0x80, 0x41, 0x60, 0x00, 0x00, 0x00, 0x04, 0x05 });
    assert_string_equal(client.error, "node 5: SDO upload 0x6041:00 (statusword): no answer within 50 ms: "
                                      "0x05040000 (SDO protocol timed out)");
    /* a late answer to the failed request, or an answer about another object, is ignored */
    co_txq_clear(&to_server);
    assert_int_equal(co_sdo_client_upload(&client, 0x6060, 0, &to_server), 0);
    struct can_frame wrong = { .can_id = 0x585, .len = 8, .data = { 0x4B, 0x41, 0x60, 0x00, 0x50, 0x02 } };
    assert_true(co_sdo_client_receive(&client, &wrong));
    assert_int_equal(client.ignored, 1);
    assert_int_equal(client.status, CO_SDO_BUSY);
    assert_int_equal(exchange(), CO_SDO_DONE);
    assert_int_equal(co_sdo_client_download(&client, 0x6040, 0, 1, 3, &to_server), -1); /* 3 bytes */
}

static void download_list(void **unused)
{
    static const co_sdo_write_t list[] = {
        { 0x6060, 0, 1, 10 }, { 0x6040, 0, 2, 0x0080 }, { 0x607A, 0, 4, 500 },
        { 0x6060, 0, 1, 12 }, { 0x6040, 0, 2, 1 },
    };
    assert_int_equal(co_sdo_client_download_list(&client, list, 5, &to_server), 0);
    co_sdo_status_t s;
    int rounds = 0;
    while ((s = exchange()) == CO_SDO_BUSY) rounds++;
    assert_int_equal(s, CO_SDO_FAILED); /* the 4th: 12 is out of range */
    assert_int_equal(rounds, 3);
    assert_int_equal(mode, 10);
    assert_int_equal(controlword, 0x0080);
    assert_int_equal(target, 500);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_RANGE);
    assert_non_null(strstr(client.error, "0x6060:00 (modes of operation)"));
    assert_int_equal(co_sdo_client_download_list(&client, list, 3, &to_server), 0);
    while ((s = exchange()) == CO_SDO_BUSY) {}
    assert_int_equal(s, CO_SDO_DONE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(download_8_16_32, setup), cmocka_unit_test_setup(upload_8_16_32, setup),
        cmocka_unit_test_setup(every_abort, setup),      cmocka_unit_test_setup(size_not_indicated, setup),
        cmocka_unit_test_setup(timeout_and_busy, setup), cmocka_unit_test_setup(download_list, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
