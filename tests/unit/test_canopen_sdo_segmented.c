/* lib/canopen segmented SDO (CiA 301 7.2.4.3) and byte objects. Each side alone against frames
 * written out here from the standard's layout (not from the encoder):
 *   initiate download  ccs=1: 001x nnes  index sub  size (e=0, s=1: 0x21; s=0: 0x20)
 *   download segment   ccs=0: 000t nnnc  7 bytes (n: bytes without data, c: last)
 *   its answer         scs=1: 001t 0000
 *   initiate upload    ccs=2: 0x40 index sub;  answer scs=2: 0x41 index sub size (segmented)
 *   upload segment     ccs=3: 011t 0000;       answer scs=0: 000t nnnc  7 bytes
 *   abort              0x80 index sub code (little-endian)
 * the toggle t starting at 0 and alternating; then client and server paired in memory for every
 * length 0..64 with random bytes. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "testing.h"
#include "canopen/co_sdo_client.h"
#include "canopen/co_sdo_server.h"

#define NODE 5
#define F(...) ((const uint8_t[8]){ __VA_ARGS__ })

static uint8_t domain[64];
static uint8_t big[300];
static uint8_t tag[8];
static uint16_t statusword = 0x0250;
static uint32_t counter_value;

/* a VISIBLE_STRING takes printable characters only: the callback sees the whole new value */
static uint32_t printable_only(void *ctx, const co_od_entry_t *e, const uint8_t *data, uint32_t len)
{
    (void)ctx;
    (void)e;
    for (uint32_t i = 0; i < len; i++)
        if (data[i] < 0x20 || data[i] > 0x7E) return CO_SDO_ABORT_RANGE;
    return 0;
}

static co_od_entry_t entries[] = {
    CO_OD_BYTES(0x2110, 0, CO_OD_RW, CO_OD_DOMAIN, domain, sizeof domain, 0),
    CO_OD_CONST_STRING(0x1008, 0, "hilrig virtual CiA 402 drive"), /* 28 bytes: 4 full segments */
    CO_OD_CONST_STRING(0x2111, 0, "hello world"),                  /* 11 bytes */
    { .index = 0x2112,
      .flags = CO_OD_RW | CO_OD_BYTES,
      .type = CO_OD_VISIBLE_STRING,
      .data = tag,
      .capacity = sizeof tag,
      .on_write_bytes = printable_only },
    CO_OD_BYTES(0x2113, 0, CO_OD_RW, CO_OD_OCTET_STRING, big, sizeof big, sizeof big), /* beyond the buffer */
    CO_OD_BYTES(0x2114, 0, CO_OD_W, CO_OD_DOMAIN, tag, sizeof tag, 0),
    CO_OD_VAR(0x6041, 0, CO_OD_R, &statusword),
    CO_OD_VAR(0x2000, 1, CO_OD_RW, &counter_value),
};
static co_od_t od = { entries, sizeof entries / sizeof entries[0] };

static co_sdo_server_t server;
static co_sdo_client_t client;
static co_txq_t to_server, to_client;

static co_od_entry_t *entry(uint16_t index) { return co_od_find(&od, index, 0); }

static int setup(void **unused)
{
    co_sdo_server_init(&server, NODE, &od);
    co_sdo_client_init(&client, NODE, 50000);
    co_txq_clear(&to_server);
    co_txq_clear(&to_client);
    memset(domain, 0, sizeof domain);
    entry(0x2110)->length = 0;
    memcpy(tag, "tag", 3);
    entry(0x2112)->length = 3;
    return 0;
}

static void expect_frame(const struct can_frame *f, uint32_t cob, const uint8_t d[8])
{
    assert_int_equal(f->can_id, cob);
    assert_int_equal(f->len, 8);
    if (memcmp(f->data, d, 8))
        fail_msg("frame 0x%03X: %02X %02X %02X %02X %02X %02X %02X %02X, expected %02X %02X %02X %02X %02X %02X %02X "
                 "%02X",
                 f->can_id, f->data[0], f->data[1], f->data[2], f->data[3], f->data[4], f->data[5], f->data[6],
                 f->data[7], d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]);
}

/* --- the server alone ------------------------------------------------------------------------ */

/* REQUEST to the server; its one answer must be ANSWER (NULL: no answer). */
static void request(const uint8_t request[8], const uint8_t *answer)
{
    struct can_frame f = { .can_id = 0x600 + NODE, .len = 8 };
    memcpy(f.data, request, 8);
    co_txq_clear(&to_client);
    assert_true(co_sdo_server_receive(&server, &f, &to_client));
    if (!answer) {
        assert_int_equal(to_client.count, 0);
        return;
    }
    assert_int_equal(to_client.count, 1);
    expect_frame(&to_client.frame[0], 0x580 + NODE, answer);
}

static void expect_domain(const char *bytes, uint32_t len)
{
    assert_int_equal(entry(0x2110)->length, len);
    assert_memory_equal(domain, bytes, len);
}

static void server_download_11_bytes(void **unused)
{
    /* size indicated: 11 */
    request(F(0x21, 0x10, 0x21, 0x00, 0x0B, 0x00, 0x00, 0x00), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    /* t=0, n=0, c=0: 7 bytes */
    request(F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' '), F(0x20, 0, 0, 0, 0, 0, 0, 0));
    expect_domain("", 0); /* nothing stored before the last segment */
    /* t=1, n=3 (4 bytes), c=1: 0001 0111 */
    request(F(0x17, 'r', 'i', 'g', '!', 0xAA, 0xBB, 0xCC), F(0x30, 0, 0, 0, 0, 0, 0, 0));
    expect_domain("hilrig rig!", 11);
    assert_int_equal(server.state, CO_SDO_SERVER_IDLE);
    assert_int_equal(server.requests, 3);
    assert_int_equal(server.aborts, 0);

    /* size not indicated (0x20): the length is what the segments brought, 7 + 7 + 2 */
    request(F(0x20, 0x10, 0x21, 0x00, 0, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20, 0, 0, 0, 0, 0, 0, 0));
    request(F(0x10, 8, 9, 10, 11, 12, 13, 14), F(0x30, 0, 0, 0, 0, 0, 0, 0));
    request(F(0x0B, 15, 16, 0, 0, 0, 0, 0), F(0x20, 0, 0, 0, 0, 0, 0, 0)); /* t=0, n=5, c=1 */
    expect_domain("\x01\x02\x03\x04\x05\x06\x07\x08\x09\x0A\x0B\x0C\x0D\x0E\x0F\x10", 16);

    /* 0 bytes: one segment without data (n=7, c=1: 0x0F) */
    request(F(0x21, 0x10, 0x21, 0x00, 0, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x0F, 0, 0, 0, 0, 0, 0, 0), F(0x20, 0, 0, 0, 0, 0, 0, 0));
    expect_domain("", 0);

    /* a numeric entry by segments: 4 bytes into the u32 0x2000:01 (t=0, n=3, c=1) */
    request(F(0x21, 0x00, 0x20, 0x01, 0x04, 0, 0, 0), F(0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0));
    request(F(0x07, 0x0D, 0xF0, 0xFE, 0xCA, 0, 0, 0), F(0x20, 0, 0, 0, 0, 0, 0, 0));
    assert_int_equal(counter_value, 0xCAFEF00Du);
}

static void server_upload_11_bytes(void **unused)
{
    request(F(0x40, 0x11, 0x21, 0x00, 0, 0, 0, 0), F(0x41, 0x11, 0x21, 0x00, 0x0B, 0x00, 0x00, 0x00));
    request(F(0x60, 0, 0, 0, 0, 0, 0, 0), F(0x00, 'h', 'e', 'l', 'l', 'o', ' ', 'w'));
    request(F(0x70, 0, 0, 0, 0, 0, 0, 0), F(0x17, 'o', 'r', 'l', 'd', 0, 0, 0)); /* t=1, n=3, c=1 */
    assert_int_equal(server.state, CO_SDO_SERVER_IDLE);
    /* the transfer is over: another segment request is one without a transfer (0x05040001) */
    request(F(0x60, 0, 0, 0, 0, 0, 0, 0), F(0x80, 0x11, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));

    /* 28 bytes: four segments of 7, the last with c=1 and n=0 */
    request(F(0x40, 0x08, 0x10, 0x00, 0, 0, 0, 0), F(0x41, 0x08, 0x10, 0x00, 28, 0, 0, 0));
    request(F(0x60), F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' '));
    request(F(0x70), F(0x10, 'v', 'i', 'r', 't', 'u', 'a', 'l'));
    request(F(0x60), F(0x00, ' ', 'C', 'i', 'A', ' ', '4', '0'));
    request(F(0x70), F(0x11, '2', ' ', 'd', 'r', 'i', 'v', 'e'));

    /* an empty byte object: segmented with size 0 (expedited cannot say 0), one empty segment */
    request(F(0x40, 0x10, 0x21, 0x00), F(0x41, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x60), F(0x0F, 0, 0, 0, 0, 0, 0, 0));
    assert_int_equal(server.aborts, 1);
}

static void server_expedited_byte_object(void **unused)
{
    /* 3 bytes expedited (0x27: n=1, e=1, s=1) into the domain, read back expedited (0x47) */
    request(F(0x27, 0x10, 0x21, 0x00, 'a', 'b', 'c', 0xEE), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    expect_domain("abc", 3);
    request(F(0x40, 0x10, 0x21, 0x00), F(0x47, 0x10, 0x21, 0x00, 'a', 'b', 'c', 0));
    /* size not indicated (0x22): 4 bytes */
    request(F(0x22, 0x10, 0x21, 0x00, 'w', 'x', 'y', 'z'), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    expect_domain("wxyz", 4);
    request(F(0x40, 0x10, 0x21, 0x00), F(0x43, 0x10, 0x21, 0x00, 'w', 'x', 'y', 'z'));
    /* co_od_read of a byte object: up to 4 bytes little-endian, longer ones refused */
    uint32_t raw = 0;
    unsigned len = 0;
    assert_int_equal(co_od_read(&od, 0x2110, 0, &raw, &len), 0);
    assert_int_equal(raw, 0x7A797877u);
    assert_int_equal(len, 4);
    assert_int_equal(co_od_read(&od, 0x1008, 0, &raw, &len), CO_SDO_ABORT_LENGTH);
    /* numeric objects as before */
    request(F(0x40, 0x41, 0x60, 0x00), F(0x4B, 0x41, 0x60, 0x00, 0x50, 0x02, 0, 0));
}

static void server_toggle_error(void **unused)
{
    request(F(0x21, 0x10, 0x21, 0x00, 14, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x10, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05)); /* t=1 first */
    expect_domain("", 0);
    request(F(0x01, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05)); /* transfer gone */
    /* the second segment repeats toggle 0 */
    request(F(0x21, 0x10, 0x21, 0x00, 14, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20));
    request(F(0x01, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05));
    expect_domain("", 0);
    /* upload */
    request(F(0x40, 0x11, 0x21, 0x00), F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    request(F(0x70), F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05));
    assert_int_equal(server.aborts, 4);
    assert_int_equal(server.last_abort, CO_SDO_ABORT_TOGGLE);
}

static void server_timeout(void **unused)
{
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    co_txq_clear(&to_client);
    assert_false(co_sdo_server_process(&server, 600000, &to_client));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20)); /* each request restarts the wait */
    co_txq_clear(&to_client);
    assert_false(co_sdo_server_process(&server, 999999, &to_client));
    assert_int_equal(to_client.count, 0);
    assert_true(co_sdo_server_process(&server, 1, &to_client)); /* 1 s of silence */
    assert_int_equal(to_client.count, 1);
    expect_frame(&to_client.frame[0], 0x585, F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x04, 0x05));
    assert_int_equal(server.timeouts, 1);
    expect_domain("", 0);
    request(F(0x17, 8, 9, 10, 11), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    /* upload; and no transfer, no timeout */
    request(F(0x40, 0x11, 0x21, 0x00), F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    co_txq_clear(&to_client);
    assert_true(co_sdo_server_process(&server, 1000000, &to_client));
    expect_frame(&to_client.frame[0], 0x585, F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x04, 0x05));
    assert_false(co_sdo_server_process(&server, 5000000, &to_client));
    assert_int_equal(to_client.count, 1);
    assert_int_equal(server.timeouts, 2);
}

static void server_length_errors(void **unused)
{
    /* indicated beyond the capacity (65 > 64): refused at once, 0x06070012 */
    request(F(0x21, 0x10, 0x21, 0x00, 65, 0, 0, 0), F(0x80, 0x10, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06));
    /* not indicated, 10 segments of 7 = 70 > 64: refused at the 10th, nothing stored */
    request(F(0x20, 0x10, 0x21, 0x00), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    for (int s = 0; s < 9; s++)
        request(F((uint8_t)((s & 1) << 4), 1, 2, 3, 4, 5, 6, 7), F((uint8_t)(0x20 | (s & 1) << 4)));
    request(F(0x11, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06));
    expect_domain("", 0);
    /* indicated 11, the segments bring 14: too high at the second */
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20));
    request(F(0x11, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06));
    /* indicated 11, the last segment after 7 + 2: too low, 0x06070013 */
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20));
    request(F(0x1B, 8, 9, 0, 0, 0, 0, 0), F(0x80, 0x10, 0x21, 0x00, 0x13, 0x00, 0x07, 0x06));
    expect_domain("", 0);
    /* a numeric entry takes exactly its size: 5 bytes into a u32 */
    request(F(0x21, 0x00, 0x20, 0x01, 5, 0, 0, 0), F(0x80, 0x00, 0x20, 0x01, 0x12, 0x00, 0x07, 0x06));
    request(F(0x20, 0x00, 0x20, 0x01), F(0x60, 0x00, 0x20, 0x01, 0, 0, 0, 0));
    request(F(0x0B, 1, 2, 0, 0, 0, 0, 0), F(0x80, 0x00, 0x20, 0x01, 0x10, 0x00, 0x07, 0x06));
    /* an object beyond the server's buffer (300 > 256): out of memory, 0x05040005, both ways */
    request(F(0x21, 0x13, 0x21, 0x00, 0x2C, 0x01, 0, 0), F(0x80, 0x13, 0x21, 0x00, 0x05, 0x00, 0x04, 0x05));
    request(F(0x40, 0x13, 0x21, 0x00), F(0x80, 0x13, 0x21, 0x00, 0x05, 0x00, 0x04, 0x05));
    /* access: read-only string, write-only domain, no object */
    request(F(0x21, 0x08, 0x10, 0x00, 8, 0, 0, 0), F(0x80, 0x08, 0x10, 0x00, 0x02, 0x00, 0x01, 0x06));
    request(F(0x40, 0x14, 0x21, 0x00), F(0x80, 0x14, 0x21, 0x00, 0x01, 0x00, 0x01, 0x06));
    request(F(0x20, 0x99, 0x21, 0x00), F(0x80, 0x99, 0x21, 0x00, 0x00, 0x00, 0x02, 0x06));
    assert_int_equal(server.aborts, 11);
}

static void server_write_callback(void **unused)
{
    /* the callback sees all 8 bytes at the last segment and refuses them (a control character):
     * the object keeps its value */
    request(F(0x21, 0x12, 0x21, 0x00, 8, 0, 0, 0), F(0x60, 0x12, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 'n', 'e', 'w', ' ', 't', 'a', 'g'), F(0x20));
    request(F(0x1D, '\n', 0, 0, 0, 0, 0, 0), F(0x80, 0x12, 0x21, 0x00, 0x30, 0x00, 0x09, 0x06));
    assert_int_equal(entry(0x2112)->length, 3);
    assert_memory_equal(tag, "tag", 3);
    request(F(0x21, 0x12, 0x21, 0x00, 8, 0, 0, 0), F(0x60, 0x12, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 'n', 'e', 'w', ' ', 't', 'a', 'g'), F(0x20));
    request(F(0x1D, '!', 0, 0, 0, 0, 0, 0), F(0x30));
    assert_int_equal(entry(0x2112)->length, 8);
    assert_memory_equal(tag, "new tag!", 8);
}

static void server_segment_without_transfer(void **unused)
{
    /* none yet: the abort names 0000:00 */
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x00, 0x00, 0x00, 0x01, 0x00, 0x04, 0x05));
    request(F(0x60), F(0x80, 0x00, 0x00, 0x00, 0x01, 0x00, 0x04, 0x05));
    /* an upload segment request in a download (and the reverse) ends it */
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x60), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    request(F(0x40, 0x11, 0x21, 0x00), F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x80, 0x11, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    /* block download (ccs=6) and upload (ccs=5): not in the subset */
    request(F(0xC6, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    request(F(0xA4, 0x11, 0x21, 0x00, 0x7F), F(0x80, 0x11, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    assert_int_equal(server.aborts, 7);
    assert_int_equal(server.requests, 9);
}

static void server_client_abort_and_new_request(void **unused)
{
    /* the client's abort ends the download: not answered, nothing stored, the next segment refused */
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20));
    request(F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x04, 0x05), NULL);
    assert_int_equal(server.client_aborts, 1);
    assert_int_equal(server.state, CO_SDO_SERVER_IDLE);
    request(F(0x17, 8, 9, 10, 11), F(0x80, 0x10, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    expect_domain("", 0);
    /* and the upload */
    request(F(0x40, 0x11, 0x21, 0x00), F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    request(F(0x60), F(0x00, 'h', 'e', 'l', 'l', 'o', ' ', 'w'));
    request(F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x00, 0x08), NULL);
    request(F(0x70), F(0x80, 0x11, 0x21, 0x00, 0x01, 0x00, 0x04, 0x05));
    /* a new initiate request while a transfer runs starts over (its client gave up) */
    request(F(0x21, 0x10, 0x21, 0x00, 11, 0, 0, 0), F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    request(F(0x00, 1, 2, 3, 4, 5, 6, 7), F(0x20));
    request(F(0x40, 0x41, 0x60, 0x00), F(0x4B, 0x41, 0x60, 0x00, 0x50, 0x02, 0, 0));
    assert_int_equal(server.superseded, 1);
    request(F(0x17, 8, 9, 10, 11), F(0x80, 0x41, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05));
    expect_domain("", 0);
    assert_int_equal(server.client_aborts, 2);
}

/* --- the client alone ------------------------------------------------------------------------ */

/* The client's next frame (after co_sdo_client_process) must be REQUEST (NULL: none). */
static co_sdo_status_t client_sends(const uint8_t *request)
{
    co_txq_clear(&to_server);
    co_sdo_status_t s = co_sdo_client_process(&client, 1000, &to_server);
    if (!request) {
        assert_int_equal(to_server.count, 0);
        return s;
    }
    assert_int_equal(to_server.count, 1);
    expect_frame(&to_server.frame[0], 0x600 + NODE, request);
    return s;
}

static void server_says(const uint8_t answer[8])
{
    struct can_frame f = { .can_id = 0x580 + NODE, .len = 8 };
    memcpy(f.data, answer, 8);
    assert_true(co_sdo_client_receive(&client, &f));
}

static void client_download_11_bytes(void **unused)
{
    assert_int_equal(co_sdo_client_download_bytes(&client, 0x2110, 0, (const uint8_t *)"hilrig rig!", 11, &to_server),
                     0);
    expect_frame(&to_server.frame[0], 0x605, F(0x21, 0x10, 0x21, 0x00, 0x0B, 0x00, 0x00, 0x00));
    server_says(F(0x60, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    assert_int_equal(client_sends(F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' ')), CO_SDO_BUSY);
    server_says(F(0x20, 0, 0, 0, 0, 0, 0, 0));
    assert_int_equal(client_sends(F(0x17, 'r', 'i', 'g', '!', 0, 0, 0)), CO_SDO_BUSY);
    server_says(F(0x30, 0, 0, 0, 0, 0, 0, 0));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    assert_int_equal(client.size, 11);
    /* 14 bytes: the second segment full and last (0x11); 0 bytes: one empty segment (0x0F) */
    const uint8_t fourteen[14] = { 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14 };
    assert_int_equal(co_sdo_client_download_bytes(&client, 0x2110, 0, fourteen, 14, &to_server), 0);
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x00, 1, 2, 3, 4, 5, 6, 7));
    server_says(F(0x20));
    client_sends(F(0x11, 8, 9, 10, 11, 12, 13, 14));
    server_says(F(0x30));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    co_txq_clear(&to_server);
    assert_int_equal(co_sdo_client_download_bytes(&client, 0x2110, 0, fourteen, 0, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, F(0x21, 0x10, 0x21, 0x00, 0, 0, 0, 0));
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x0F, 0, 0, 0, 0, 0, 0, 0));
    server_says(F(0x20));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    /* 1..4 bytes go expedited (0x27: 3 bytes) */
    co_txq_clear(&to_server);
    assert_int_equal(co_sdo_client_download_bytes(&client, 0x2110, 0, (const uint8_t *)"abc", 3, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, F(0x27, 0x10, 0x21, 0x00, 'a', 'b', 'c', 0));
    server_says(F(0x60, 0x10, 0x21, 0x00));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
}

static void client_upload_11_bytes(void **unused)
{
    uint8_t buf[64] = { 0 };
    assert_int_equal(co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server), 0);
    expect_frame(&to_server.frame[0], 0x605, F(0x40, 0x11, 0x21, 0x00, 0, 0, 0, 0));
    server_says(F(0x41, 0x11, 0x21, 0x00, 0x0B, 0x00, 0x00, 0x00));
    client_sends(F(0x60, 0, 0, 0, 0, 0, 0, 0));
    server_says(F(0x00, 'h', 'e', 'l', 'l', 'o', ' ', 'w'));
    client_sends(F(0x70, 0, 0, 0, 0, 0, 0, 0));
    server_says(F(0x17, 'o', 'r', 'l', 'd', 0xEE, 0xEE, 0xEE));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    assert_int_equal(client.size, 11);
    assert_memory_equal(buf, "hello world\0", 12); /* the unused bytes not copied */
    /* size not indicated (0x40): the segments say the length */
    memset(buf, 0, sizeof buf);
    co_txq_clear(&to_server);
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x40, 0x11, 0x21, 0x00, 0, 0, 0, 0));
    client_sends(F(0x60));
    server_says(F(0x0B, 'h', 'i', 0, 0, 0, 0, 0)); /* t=0, n=5, c=1 */
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    assert_int_equal(client.size, 2);
    assert_memory_equal(buf, "hi", 2);
    /* expedited answers into bytes: 2 bytes (0x4B) */
    co_txq_clear(&to_server);
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x4B, 0x11, 0x21, 0x00, 'o', 'k', 0xEE, 0xEE));
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    assert_int_equal(client.size, 2);
    assert_memory_equal(buf, "ok", 2);
    /* a value upload the server answers by segments (legal for any length): 0x6041, 2 bytes */
    co_txq_clear(&to_server);
    co_sdo_client_upload(&client, 0x6041, 0, &to_server);
    server_says(F(0x41, 0x41, 0x60, 0x00, 2, 0, 0, 0));
    client_sends(F(0x60));
    server_says(F(0x0B, 0x50, 0x02, 0, 0, 0, 0, 0)); /* t=0, n=5, c=1 */
    assert_int_equal(client_sends(NULL), CO_SDO_DONE);
    assert_int_equal(client.value, 0x0250);
    assert_int_equal(client.size, 2);
}

static void client_toggle_error(void **unused)
{
    uint8_t buf[64];
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    client_sends(F(0x60));
    server_says(F(0x00, 'h', 'e', 'l', 'l', 'o', ' ', 'w'));
    client_sends(F(0x70));
    server_says(F(0x07, 'o', 'r', 'l', 'd', 0, 0, 0)); /* t=0 again */
    assert_int_equal(client_sends(F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05)), CO_SDO_FAILED);
    assert_string_equal(client.error,
                        "node 5: SDO upload 0x2111:00 (manufacturer-specific object): segment 2 after 7 "
                        "of 11 bytes: wrong toggle bit (abort sent): 0x05030000 (toggle bit not alternated)");
    /* download: the server's answer with t=1 to the first segment */
    co_txq_clear(&to_server);
    co_sdo_client_download_bytes(&client, 0x2110, 0, (const uint8_t *)"hilrig rig!", 11, &to_server);
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' '));
    server_says(F(0x30));
    assert_int_equal(client_sends(F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05)), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_TOGGLE);
    assert_non_null(strstr(client.error, "download 0x2110:00 (manufacturer-specific object): segment 1 after 0 of 11"));
}

static void client_timeout(void **unused)
{
    uint8_t buf[64];
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    client_sends(F(0x60)); /* the wait starts here */
    for (int t = 0; t < 49; t++) assert_int_equal(client_sends(NULL), CO_SDO_BUSY);
    server_says(F(0x00, 'h', 'e', 'l', 'l', 'o', ' ', 'w')); /* after 49 ms: in time */
    client_sends(F(0x70));
    for (int t = 0; t < 49; t++) assert_int_equal(client_sends(NULL), CO_SDO_BUSY);
    assert_int_equal(client_sends(F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x04, 0x05)), CO_SDO_FAILED); /* 50 ms */
    assert_string_equal(client.error, "node 5: SDO upload 0x2111:00 (manufacturer-specific object): segment 2 after 7 "
                                      "of 11 bytes: no answer within 50 ms: 0x05040000 (SDO protocol timed out)");
    /* download */
    co_txq_clear(&to_server);
    co_sdo_client_download_bytes(&client, 0x2110, 0, (const uint8_t *)"hilrig rig!", 11, &to_server);
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' '));
    for (int t = 0; t < 49; t++) client_sends(NULL);
    assert_int_equal(client_sends(F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x04, 0x05)), CO_SDO_FAILED);
    assert_non_null(strstr(client.error, "segment 1 after 0 of 11 bytes: no answer within 50 ms"));
}

static void client_server_abort_midway(void **unused)
{
    uint8_t buf[64];
    co_sdo_client_upload_bytes(&client, 0x1008, 0, buf, sizeof buf, &to_server);
    server_says(F(0x41, 0x08, 0x10, 0x00, 28, 0, 0, 0));
    client_sends(F(0x60));
    server_says(F(0x00, 'h', 'i', 'l', 'r', 'i', 'g', ' '));
    client_sends(F(0x70));
    server_says(F(0x80, 0x08, 0x10, 0x00, 0x20, 0x00, 0x00, 0x08));
    assert_int_equal(client_sends(NULL), CO_SDO_FAILED); /* nothing sent back */
    assert_int_equal(client.abort_code, 0x08000020u);
    assert_string_equal(client.error,
                        "node 5: SDO upload 0x1008:00 (manufacturer device name): segment 2 after 7 of 28 bytes: "
                        "aborted by the drive: 0x08000020 (data cannot be transferred or stored)");
    /* download, after two segments; an abort about another object is not this transfer's */
    co_txq_clear(&to_server);
    const uint8_t twenty[20] = { 0 };
    co_sdo_client_download_bytes(&client, 0x2110, 0, twenty, 20, &to_server);
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x00));
    server_says(F(0x20));
    client_sends(F(0x10));
    server_says(F(0x20)); /* the second segment's answer with t=0: abort */
    assert_int_equal(client_sends(F(0x80, 0x10, 0x21, 0x00, 0x00, 0x00, 0x03, 0x05)), CO_SDO_FAILED);
    co_txq_clear(&to_server);
    co_sdo_client_download_bytes(&client, 0x2110, 0, twenty, 20, &to_server);
    server_says(F(0x60, 0x10, 0x21, 0x00));
    client_sends(F(0x00));
    server_says(F(0x20));
    client_sends(F(0x10));
    uint32_t ignored = client.ignored;
    server_says(F(0x80, 0x11, 0x21, 0x00, 0x00, 0x00, 0x00, 0x08));
    server_says(F(0x60, 0x10, 0x21, 0x00)); /* an initiate answer: not a segment's */
    assert_int_equal(client.ignored, ignored + 2);
    server_says(F(0x80, 0x10, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06));
    assert_int_equal(client_sends(NULL), CO_SDO_FAILED);
    assert_string_equal(client.error,
                        "node 5: SDO download 0x2110:00 (manufacturer-specific object): segment 2 after 7 of 20 "
                        "bytes: aborted by the drive: 0x06070012 (data type does not match, length too high)");
}

static void client_capacity(void **unused)
{
    uint8_t buf[8];
    /* indicated 11 > 8: abort 0x06070012 at once */
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
    assert_int_equal(client_sends(F(0x80, 0x11, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06)), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_TOO_LONG);
    assert_non_null(strstr(client.error, "the drive announces 11 bytes, more than the buffer's 8 (abort sent)"));
    /* not indicated: the second segment would bring 14 */
    co_txq_clear(&to_server);
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, sizeof buf, &to_server);
    server_says(F(0x40, 0x11, 0x21, 0x00));
    client_sends(F(0x60));
    server_says(F(0x00, 1, 2, 3, 4, 5, 6, 7));
    client_sends(F(0x70));
    server_says(F(0x11, 8, 9, 10, 11, 12, 13, 14));
    assert_int_equal(client_sends(F(0x80, 0x11, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06)), CO_SDO_FAILED);
    assert_non_null(strstr(client.error, "segment 2 after 7 bytes: more bytes than the buffer's 8 (abort sent)"));
    /* indicated 11, the segments bring 14 into a large buffer; indicated 11, the last after 7 */
    uint8_t large[64];
    for (int shorter = 0; shorter < 2; shorter++) {
        co_txq_clear(&to_server);
        co_sdo_client_upload_bytes(&client, 0x2111, 0, large, sizeof large, &to_server);
        server_says(F(0x41, 0x11, 0x21, 0x00, 11, 0, 0, 0));
        client_sends(F(0x60));
        server_says(shorter ? F(0x01, 1, 2, 3, 4, 5, 6, 7) : F(0x00, 1, 2, 3, 4, 5, 6, 7));
        if (shorter) {
            client_sends(F(0x80, 0x11, 0x21, 0x00, 0x13, 0x00, 0x07, 0x06));
            assert_non_null(strstr(client.error, "the last segment came early (abort sent): 0x06070013"));
            continue;
        }
        client_sends(F(0x70));
        server_says(F(0x11, 8, 9, 10, 11, 12, 13, 14));
        client_sends(F(0x80, 0x11, 0x21, 0x00, 0x12, 0x00, 0x07, 0x06));
        assert_non_null(strstr(client.error, "more bytes than the drive announced"));
    }
    /* an expedited answer of 4 bytes into 2: fails, no abort (that transfer is over) */
    co_txq_clear(&to_server);
    co_sdo_client_upload_bytes(&client, 0x2111, 0, buf, 2, &to_server);
    server_says(F(0x43, 0x11, 0x21, 0x00, 1, 2, 3, 4));
    assert_int_equal(client_sends(NULL), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_TOO_LONG);
    /* a value upload answered with 8 bytes */
    co_txq_clear(&to_server);
    co_sdo_client_upload(&client, 0x6041, 0, &to_server);
    server_says(F(0x41, 0x41, 0x60, 0x00, 8, 0, 0, 0));
    client_sends(F(0x80, 0x41, 0x60, 0x00, 0x12, 0x00, 0x07, 0x06));
    assert_int_equal(client.status, CO_SDO_FAILED);
}

/* --- client and server paired ---------------------------------------------------------------- */

/* Every frame of one side to the other until both are quiet; the frames on the bus counted. */
static co_sdo_status_t run(unsigned *frames)
{
    co_sdo_status_t s;
    for (int round = 0; round < 100; round++) {
        for (unsigned i = 0; i < to_server.count; i++) co_sdo_server_receive(&server, &to_server.frame[i], &to_client);
        *frames += to_server.count + to_client.count;
        co_txq_clear(&to_server);
        for (unsigned i = 0; i < to_client.count; i++) co_sdo_client_receive(&client, &to_client.frame[i]);
        co_txq_clear(&to_client);
        if ((s = co_sdo_client_process(&client, 1000, &to_server)) != CO_SDO_BUSY && !to_server.count) return s;
    }
    fail_msg("the transfer does not end");
    return CO_SDO_FAILED;
}

static void paired_every_length(void **unused)
{
    uint8_t data[64], back[64];
    for (uint32_t len = 0; len <= 64; len++) {
        for (uint32_t i = 0; i < len; i++) data[i] = (uint8_t)uniform(0, 256);
        unsigned frames = 0;
        assert_int_equal(co_sdo_client_download_bytes(&client, 0x2110, 0, data, len, &to_server), 0);
        assert_int_equal(run(&frames), CO_SDO_DONE);
        /* request and answer for the initiate, and per segment: ceil(len / 7), one at least */
        unsigned want = len >= 1 && len <= 4 ? 2 : 2 + 2 * (len ? (len + 6) / 7 : 1);
        if (frames != want) fail_msg("download of %u bytes: %u frames, %u expected", len, frames, want);
        assert_int_equal(entry(0x2110)->length, len);
        assert_memory_equal(domain, data, len);
        memset(back, 0xA5, sizeof back);
        frames = 0;
        assert_int_equal(co_sdo_client_upload_bytes(&client, 0x2110, 0, back, len, &to_server), 0);
        assert_int_equal(run(&frames), CO_SDO_DONE);
        if (frames != want) fail_msg("upload of %u bytes: %u frames, %u expected", len, frames, want);
        assert_int_equal(client.size, len);
        assert_memory_equal(back, data, len);
        if (len < 64) assert_int_equal(back[len], 0xA5);
    }
    /* 65 bytes: the server refuses at the initiate */
    uint8_t more[65] = { 0 };
    unsigned frames = 0;
    co_sdo_client_download_bytes(&client, 0x2110, 0, more, 65, &to_server);
    assert_int_equal(run(&frames), CO_SDO_FAILED);
    assert_int_equal(client.abort_code, CO_SDO_ABORT_TOO_LONG);
    assert_int_equal(entry(0x2110)->length, 64);
    /* the client times out mid-transfer (the server's answers lost): its abort ends the server's transfer */
    co_sdo_client_download_bytes(&client, 0x2110, 0, more, 20, &to_server);
    co_sdo_server_receive(&server, &to_server.frame[0], &to_client);
    co_sdo_client_receive(&client, &to_client.frame[0]);
    co_txq_clear(&to_server);
    co_txq_clear(&to_client);
    co_sdo_status_t s;
    while ((s = co_sdo_client_process(&client, 1000, &to_server)) == CO_SDO_BUSY) {
        for (unsigned i = 0; i < to_server.count; i++) co_sdo_server_receive(&server, &to_server.frame[i], &to_client);
        co_txq_clear(&to_server);
        co_txq_clear(&to_client); /* lost */
    }
    assert_int_equal(s, CO_SDO_FAILED);
    co_sdo_server_receive(&server, &to_server.frame[0], &to_client); /* the client's abort */
    assert_int_equal(server.state, CO_SDO_SERVER_IDLE);
    assert_int_equal(server.client_aborts, 1);
    assert_int_equal(entry(0x2110)->length, 64);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(server_download_11_bytes, setup),
        cmocka_unit_test_setup(server_upload_11_bytes, setup),
        cmocka_unit_test_setup(server_expedited_byte_object, setup),
        cmocka_unit_test_setup(server_toggle_error, setup),
        cmocka_unit_test_setup(server_timeout, setup),
        cmocka_unit_test_setup(server_length_errors, setup),
        cmocka_unit_test_setup(server_write_callback, setup),
        cmocka_unit_test_setup(server_segment_without_transfer, setup),
        cmocka_unit_test_setup(server_client_abort_and_new_request, setup),
        cmocka_unit_test_setup(client_download_11_bytes, setup),
        cmocka_unit_test_setup(client_upload_11_bytes, setup),
        cmocka_unit_test_setup(client_toggle_error, setup),
        cmocka_unit_test_setup(client_timeout, setup),
        cmocka_unit_test_setup(client_server_abort_midway, setup),
        cmocka_unit_test_setup(client_capacity, setup),
        cmocka_unit_test_setup(paired_every_length, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
