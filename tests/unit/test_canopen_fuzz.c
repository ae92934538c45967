/* lib/canopen fuzz: 1 000 000 random frames (random or relevant COB-ID, DLC 0..15 including the
 * invalid 9..15, random data biased towards the commands that matter, random RTR/ERR/EFF flags)
 * fed to every receive function of a master's and a drive's objects. Checked on every frame:
 * no crash (also under SAN=1), nothing applied from a frame that is not a valid one for the
 * object (the drive's dictionary and targets, the master's mirror; a domain written by SDO only
 * by an expedited download or the last segment of a segmented one, and answered; the client's
 * byte uploads never beyond their buffer), the drive's statusword a
 * CiA 402 state; at the end every object's counters add up to frame counts kept here. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>
#include "testing.h"
#include "canopen/co_cia402.h"
#include "canopen/co_emcy.h"
#include "canopen/co_heartbeat.h"
#include "canopen/co_nmt.h"
#include "canopen/co_pdo.h"
#include "canopen/co_sdo_client.h"
#include "canopen/co_sdo_server.h"
#include "canopen/co_sync.h"

#define FRAMES 1000000
#define NODE 2
#define DOMAIN_MAX 16

static uint8_t domain[DOMAIN_MAX];

static unsigned pick(unsigned n) { return (unsigned)uniform(0, n) % n; }

/* the drive's process data and dictionary */
typedef struct {
    uint16_t controlword, statusword;
    int32_t target_velocity, velocity;
    int8_t mode;
    uint16_t hb_period_ms;
    uint32_t cob_id, map[CO_PDO_MAP_MAX]; /* RPDO2's records, reachable by SDO */
    uint8_t trans_type, map_count;
    uint16_t event_timer_ms;
    uint32_t hb_entry[2];
} drive_values_t;

static drive_values_t snapshot(const drive_values_t *v, const co_pdo_t *rpdo2, const co_hb_consumer_t *hb)
{
    drive_values_t s;
    memset(&s, 0, sizeof s); /* padding too: compared with memcmp */
    s.controlword = v->controlword;
    s.statusword = v->statusword;
    s.target_velocity = v->target_velocity;
    s.velocity = v->velocity;
    s.mode = v->mode;
    s.hb_period_ms = v->hb_period_ms;
    s.cob_id = rpdo2->cob_id;
    memcpy(s.map, rpdo2->map, sizeof s.map);
    s.trans_type = rpdo2->trans_type;
    s.map_count = rpdo2->map_count;
    s.event_timer_ms = rpdo2->event_timer_ms;
    memcpy(s.hb_entry, hb->entry, sizeof s.hb_entry);
    return s;
}

/* a classical 11-bit data frame of 0..8 bytes: the only kind any object may act on */
static bool data_frame(const struct can_frame *f, uint32_t cob)
{
    return f->can_id == cob && f->len <= 8; /* flags set make can_id differ */
}

static void random_frame(struct can_frame *f)
{
    static const uint32_t cobs[] = { 0x000, 0x080, 0x082, 0x182, 0x202, 0x302, 0x582, 0x602, 0x702, 0x703 };
    /* expedited, segmented (initiate 0x20/0x21/0x41, segments 0x00.. 0x1F, 0x60/0x70), abort, block */
    static const uint8_t sdo_cmd[] = { 0x2F, 0x2B, 0x27, 0x23, 0x22, 0x21, 0x20, 0x40, 0x41, 0x80, 0x60, 0x70,
                                       0x43, 0x4F, 0xE0, 0x00, 0x10, 0x01, 0x11, 0x0B, 0x1B, 0x0F, 0x30, 0x20 };
    static const uint16_t sdo_index[] = { 0x6040, 0x6060, 0x60FF, 0x6041, 0x1401, 0x1601,
                                          0x1016, 0x1017, 0x1234, 0x2110, 0x1008 };
    static const uint8_t nmt_cmd[] = { 0x01, 0x02, 0x80, 0x81, 0x82 };
    static const uint8_t hb_state[] = { 0x00, 0x04, 0x05, 0x7F };
    memset(f, 0, sizeof *f);
    for (int i = 0; i < 8; i++) f->data[i] = (uint8_t)pick(256);
    f->can_id = pick(10) < 7 ? cobs[pick(sizeof cobs / sizeof cobs[0])] : pick(0x800);
    uint32_t cob = f->can_id;
    static const uint8_t right_len[] = { 2, 0, 8, 6, 6, 6, 8, 8, 1, 1 };
    unsigned len = pick(16);
    for (unsigned i = 0; i < sizeof cobs / sizeof cobs[0]; i++)
        if (cobs[i] == cob && pick(10) < 6) len = right_len[i];
    f->len = (uint8_t)len;
    if (cob == 0x602 || cob == 0x582) {
        if (pick(4)) f->data[0] = sdo_cmd[pick(sizeof sdo_cmd)];
        if (pick(4)) co_put_u16(f->data + 1, sdo_index[pick(sizeof sdo_index / sizeof sdo_index[0])]);
        if (pick(4)) f->data[3] = pick(2) ? 0 : (uint8_t)pick(10);
        if ((f->data[0] & 0xE3) == 0x21 && pick(2)) co_put_u32(f->data + 4, pick(24)); /* a segmented size */
    } else if (cob == 0x000) {
        if (pick(4)) f->data[0] = nmt_cmd[pick(sizeof nmt_cmd)];
        if (pick(2)) f->data[1] = pick(2) ? 0 : NODE;
    } else if (cob == 0x202 && pick(2)) { /* targets near the range +-100000 */
        co_put_u32(f->data + 2, (uint32_t)(int32_t)uniform(-200000, 200000));
    } else if (cob >= 0x701 && pick(4)) {
        f->data[0] = hb_state[pick(sizeof hb_state)];
    }
    unsigned flags = pick(20);
    if (flags == 0) f->can_id = CAN_EFF_FLAG | pick(1u << 29);
    if (flags == 1) f->can_id |= CAN_RTR_FLAG;
    if (flags == 2) f->can_id |= CAN_ERR_FLAG;
}

static void million_random_frames(void **unused)
{
    /* the drive: dictionary, SDO server, NMT slave, SYNC consumer, RPDO1 (fixed), RPDO2 (by SDO),
     * heartbeat consumer, CiA 402 state machine */
    static drive_values_t v = { .mode = 9 };
    static co_pdo_t rpdo1, rpdo2, m_tpdo_in;
    static co_hb_consumer_t d_hb;
    co_hb_consumer_init(&d_hb);
    co_hb_consumer_set(&d_hb, 1, 3, 100); /* count 2 */
    co_od_entry_t e[32] = {
        CO_OD_VAR(0x6040, 0, CO_OD_RW | CO_OD_PDO, &v.controlword),
        CO_OD_RANGE(0x60FF, 0, CO_OD_RW | CO_OD_PDO, &v.target_velocity, -100000, 100000),
        CO_OD_VAR(0x6041, 0, CO_OD_R | CO_OD_PDO, &v.statusword),
        CO_OD_VAR(0x606C, 0, CO_OD_R | CO_OD_PDO, &v.velocity),
        CO_OD_RANGE(0x6060, 0, CO_OD_RW, &v.mode, 8, 10),
        CO_OD_VAR(0x1017, 0, CO_OD_RW, &v.hb_period_ms),
        CO_OD_BYTES(0x2110, 0, CO_OD_RW, CO_OD_DOMAIN, domain, DOMAIN_MAX, 0),
        CO_OD_CONST_STRING(0x1008, 0, "fuzzed drive"),
    };
    co_od_t od = { e, 8 };
    co_pdo_init(&rpdo1, &od, false, 0x202, 1);
    const uint32_t map1[] = { CO_PDO_MAP(0x6040, 0, 16), CO_PDO_MAP(0x60FF, 0, 32) };
    assert_int_equal(co_pdo_set_mapping(&rpdo1, map1, 2), 0);
    co_pdo_init(&rpdo2, &od, false, 0x302, 1);
    rpdo2.cob_id = 0x302;
    rpdo2.trans_type = 1;
    od.count += co_pdo_od_entries(&rpdo2, 0x1401, 0x1601, e + od.count, 32 - od.count);
    od.count += co_hb_consumer_od_entries(&d_hb, e + od.count, 32 - od.count);
    assert_int_equal(od.count, 8 + 13 + 3);
    co_sdo_server_t server;
    co_sdo_server_init(&server, NODE, &od);
    server.timeout_us = 20000; /* 20 frames: some transfers time out between the random requests */
    co_nmt_slave_t nmt_s;
    co_sync_consumer_t sync_c;
    co_402_drive_t drive;
    co_txq_t out;
    co_nmt_slave_init(&nmt_s, NODE, &out);
    co_sync_consumer_init(&sync_c, 1000);
    co_402_drive_init(&drive);

    /* the master: NMT master, heartbeat and EMCY consumers, SDO client, the drive's TPDO1 */
    static uint16_t m_status;
    static int32_t m_velocity;
    co_od_entry_t me[] = {
        CO_OD_VAR(0x6041, 0, CO_OD_RW | CO_OD_PDO, &m_status),
        CO_OD_VAR(0x606C, 0, CO_OD_RW | CO_OD_PDO, &m_velocity),
    };
    co_od_t m_od = { me, 2 };
    co_pdo_init(&m_tpdo_in, &m_od, false, 0x182, 1);
    const uint32_t map_in[] = { CO_PDO_MAP(0x6041, 0, 16), CO_PDO_MAP(0x606C, 0, 32) };
    assert_int_equal(co_pdo_set_mapping(&m_tpdo_in, map_in, 2), 0);
    static co_nmt_master_t nmt_m;
    static co_emcy_consumer_t emcy;
    co_hb_consumer_t hb;
    co_sdo_client_t client;
    co_nmt_master_init(&nmt_m);
    co_emcy_consumer_init(&emcy);
    co_hb_consumer_init(&hb);
    co_hb_consumer_set(&hb, 0, NODE, 50);
    co_sdo_client_init(&client, NODE, 1000000000);

    /* frame counts kept here, from the frames alone */
    unsigned n_rpdo = 0, n_rpdo_ok = 0, n_sdo = 0, n_client = 0, n_answers = 0, n_sync = 0, n_sync_ok = 0, n_emcy = 0,
             n_emcy_ok = 0, n_nmt_cmd = 0, n_nmt_bad = 0, n_tpdo_in_ok = 0, n_hb_bad = 0, n_domain_segmented = 0,
             n_client_steps = 0, n_segmented_done = 0;
    /* the client's byte uploads go into 8 bytes, a guard after them */
    static const uint8_t guard[4] = { 0x5A, 0x5A, 0x5A, 0x5A };
    uint8_t upload[8 + sizeof guard];
    memcpy(upload + 8, guard, sizeof guard);
    struct can_frame f;
    for (long k = 0; k < FRAMES; k++) {
        random_frame(&f);
        co_txq_clear(&out);
        if (client.status != CO_SDO_BUSY && pick(2)) co_sdo_client_upload(&client, 0x6041, 0, &out);
        else if (client.status != CO_SDO_BUSY) co_sdo_client_upload_bytes(&client, 0x2110, 0, upload, 8, &out);

        /* RPDO1: valid iff 0x202, 6 bytes, target within +-100000 */
        drive_values_t before = snapshot(&v, &rpdo2, &d_hb);
        co_pdo_receive(&rpdo1, &f);
        if (data_frame(&f, 0x202)) n_rpdo++;
        int32_t t = (int32_t)co_get_u32(f.data + 2);
        if (data_frame(&f, 0x202) && f.len == 6 && t >= -100000 && t <= 100000) {
            n_rpdo_ok++;
            assert_int_equal(v.controlword, co_get_u16(f.data));
            assert_int_equal(v.target_velocity, t);
            before = snapshot(&v, &rpdo2, &d_hb);
        }
        drive_values_t after = snapshot(&v, &rpdo2, &d_hb);
        assert_memory_equal(&before, &after, sizeof before);

        /* SDO server: only an 8-byte expedited download request, or the last segment of a
         * segmented one, may change anything; the domain all at once, and its change answered */
        const co_od_entry_t *dom = &e[6];
        uint8_t dom_before[DOMAIN_MAX];
        uint32_t dom_length = dom->length;
        memcpy(dom_before, domain, DOMAIN_MAX);
        co_sdo_server_state_t state0 = server.state;
        unsigned out0 = out.count;
        co_sdo_server_receive(&server, &f, &out);
        if (data_frame(&f, 0x602)) n_sdo++;
        bool sdo8 = data_frame(&f, 0x602) && f.len == 8;
        bool expedited = sdo8 && (f.data[0] >> 5) == 1 && (f.data[0] & 2);
        bool last_segment = sdo8 && state0 == CO_SDO_SERVER_DOWNLOAD && (f.data[0] >> 5) == 0 && (f.data[0] & 1);
        after = snapshot(&v, &rpdo2, &d_hb);
        if (!expedited && !last_segment) assert_memory_equal(&before, &after, sizeof before);
        if (last_segment && out.count == out0 + 1 && (out.frame[out0].data[0] & 0xEF) == 0x20) n_segmented_done++;
        if (dom->length != dom_length || memcmp(dom_before, domain, DOMAIN_MAX)) {
            assert_true(expedited || last_segment);
            assert_int_equal(out.count, out0 + 1);
            uint8_t answer = out.frame[out0].data[0];
            assert_true(expedited ? answer == 0x60 : (answer & 0xEF) == 0x20);
            n_domain_segmented += last_segment;
        }
        assert_true(dom->length <= DOMAIN_MAX);
        assert_true(v.mode >= 8 && v.mode <= 10);
        assert_true(v.target_velocity >= -100000 && v.target_velocity <= 100000);
        assert_true(rpdo2.map_count <= CO_PDO_MAP_MAX);
        co_pdo_receive(&rpdo2, &f); /* whatever SDO made of it */

        co_nmt_slave_receive(&nmt_s, &f, &out);
        if (data_frame(&f, 0x000)) {
            bool ours = f.len == 2 && (f.data[1] == 0 || f.data[1] == NODE);
            bool known = f.data[0] == 1 || f.data[0] == 2 || f.data[0] == 0x80 || f.data[0] == 0x81 ||
                         f.data[0] == 0x82;
            if (f.len != 2 || (ours && !known)) n_nmt_bad++;
            if (ours && known) n_nmt_cmd++;
        }
        co_sync_consumer_receive(&sync_c, &f);
        if (data_frame(&f, 0x080)) {
            n_sync++;
            n_sync_ok += f.len <= 1;
        }
        co_hb_consumer_receive(&d_hb, &f);
        co_402_drive_step(&drive, v.controlword, pick(2));
        v.statusword = co_402_statusword(drive.state);
        assert_int_equal(co_402_state(v.statusword), drive.state);

        /* master side */
        uint16_t s0 = m_status;
        int32_t v0 = m_velocity;
        co_pdo_receive(&m_tpdo_in, &f);
        if (data_frame(&f, 0x182) && f.len == 6) {
            n_tpdo_in_ok++;
            assert_int_equal(m_status, co_get_u16(f.data));
            assert_int_equal(m_velocity, (int32_t)co_get_u32(f.data + 2));
        } else {
            assert_int_equal(m_status, s0);
            assert_int_equal(m_velocity, v0);
        }
        co_nmt_master_receive(&nmt_m, &f);
        co_hb_consumer_receive(&hb, &f);
        bool hb_frame = false;
        for (uint32_t c = 0x701; c <= 0x77F; c++) hb_frame |= data_frame(&f, c) && f.len == 1;
        if (hb_frame) {
            uint8_t s = f.data[0];
            n_hb_bad += s != 0 && s != 4 && s != 5 && s != 0x7F;
        }
        co_emcy_consumer_receive(&emcy, &f);
        for (uint32_t c = 0x081; c <= 0x0FF; c++)
            if (data_frame(&f, c)) {
                n_emcy++;
                n_emcy_ok += f.len == 8;
            }
        co_sdo_status_t before_client = client.status;
        bool was_segmented = client.segmented;
        uint32_t ignored0 = client.ignored;
        co_sdo_client_receive(&client, &f);
        if (data_frame(&f, 0x582)) n_client++;
        if (before_client == CO_SDO_BUSY && client.status != CO_SDO_BUSY) {
            n_answers++;
        } else if (data_frame(&f, 0x582) && client.ignored == ignored0) { /* a step of a segmented upload */
            bool ours = co_get_u16(f.data + 1) == client.index && f.data[3] == client.subindex;
            assert_true(f.len == 8 && (was_segmented ? f.data[0] >> 5 == 0 : (f.data[0] & 0xE2) == 0x40 && ours));
            n_client_steps++;
        }
        assert_memory_equal(upload + 8, guard, sizeof guard); /* never beyond the capacity */

        co_sync_consumer_process(&sync_c, 1000);
        co_hb_consumer_process(&hb, 1000);
        co_hb_consumer_process(&d_hb, 1000);
        co_pdo_process(&rpdo1, 1000);
        co_nmt_master_process(&nmt_m, 1000);
        co_sdo_client_process(&client, 1000, &out);
        co_sdo_server_process(&server, 1000, &out);
    }
    print_message(
        "rpdo %u frames (%u applied), sdo %u requests (%u aborts), nmt %u commands, sync %u, emcy %u (%u ok), "
        "client answers %u (%u segmented steps); segmented downloads %u (%u into the domain), "
        "server timeouts %u, superseded %u\n",
        n_rpdo, n_rpdo_ok, n_sdo, server.aborts, n_nmt_cmd, n_sync, n_emcy, n_emcy_ok, n_answers, n_client_steps,
        n_segmented_done, n_domain_segmented, server.timeouts, server.superseded);
    assert_int_equal(rpdo1.received, n_rpdo_ok);
    assert_int_equal(rpdo1.received + rpdo1.wrong_length + rpdo1.out_of_range, n_rpdo);
    assert_true(rpdo1.wrong_length > 0 && rpdo1.out_of_range > 0 && rpdo1.received > 0);
    assert_int_equal(server.requests + server.malformed + server.client_aborts, n_sdo);
    assert_true(server.requests > server.aborts && server.aborts > 0);
    assert_int_equal(nmt_s.commands, n_nmt_cmd);
    assert_int_equal(nmt_s.malformed, n_nmt_bad);
    assert_int_equal(sync_c.received, n_sync_ok);
    assert_int_equal(sync_c.malformed, n_sync - n_sync_ok);
    assert_int_equal(emcy.received, n_emcy_ok);
    assert_int_equal(emcy.malformed, n_emcy - n_emcy_ok);
    assert_int_equal(m_tpdo_in.received, n_tpdo_in_ok);
    assert_int_equal(nmt_m.malformed, n_hb_bad);
    assert_int_equal(client.ignored + n_answers + n_client_steps, n_client);
    assert_true(n_answers > 0 && n_client_steps > 0);
    assert_true(n_domain_segmented > 0 && server.timeouts > 0 && server.superseded > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(million_random_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
