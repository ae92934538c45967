/* The allocation-free codecs of lib/msg against lcm-gen's own, over a real LCM instance on
 * memq:// (LCM's in-process provider for unit tests). */
#include <errno.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <lcm/lcm.h>
#include "core/msg.h"

static rig_state_t received;
static int got;

static void on_state(const lcm_recv_buf_t *rbuf, const char *ch, const rig_state_t *msg, void *user)
{
    rig_state_t *copy = rig_state_t_copy(msg); /* decoded by lcm-gen's code: the reference */
    received = *copy;
    free(copy);
    got++;
}

static msg_state_t sample_state(void)
{
    msg_state_t s = { .utime = 1700000000123456,
                      .seq = 42,
                      .backend = RIG_STATE_T_BACKEND_SIM,
                      .num_joints = 2,
                      .applied_mode = RIG_COMMAND_T_MODE_VOLTAGE,
                      .num_strain = 3,
                      .num_force = 1,
                      .num_aux = 2,
                      .command_seq = 41,
                      .fault = RIG_STATE_T_FAULT_COMMAND_STALE | RIG_STATE_T_FAULT_DRIVE,
                      .fault_node = 3 };
    strcpy(s.fault_reason, "node 3: EMCY 0x5000 (device hardware)");
    strcpy(s.second_source, "controller pid 4242 id 5f3a9c0112ab34cd");
    s.num_refused = 2;
    strcpy(s.refused[0].channel, "RIG_COMMAND");
    strcpy(s.refused[1].channel, "RIG_FORCE");
    for (int r = 0; r < SEAL_REASONS; r++)
        s.refused[0].count[r] = 10 + r, s.refused[1].count[r] = (int64_t)1 << (40 + r);
    strcpy(s.joint_name[0], "R1");
    strcpy(s.joint_name[1], "joint_two_name"); /* 14 chars + NUL: near the capacity */
    for (int j = 0; j < 2; j++) {
        s.position[j] = 0.1 * (j + 1);
        s.velocity[j] = -1.5 * j;
        s.effort[j] = 1e-3;
        s.current[j] = j ? NAN : 2.5;
        s.applied[j] = 24.0 - j;
    }
    for (int i = 0; i < 3; i++) s.strain[i] = 1e-6 * i;
    s.force[0] = -9.81;
    s.aux[0] = 0.25;
    s.aux[1] = -1e-3;
    return s;
}

/* Our encoder's bytes decode with lcm-gen's decoder to the same values, through memq. */
static void state_round_trip_memq(void **unused)
{
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    rig_state_t_subscription_t *sub = rig_state_t_subscribe(lcm, "RIG_STATE", on_state, NULL);
    msg_state_t s = sample_state();
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    assert_true(n > 0);
    assert_int_equal(lcm_publish(lcm, "RIG_STATE", buf, n), 0);
    got = 0;
    assert_int_equal(lcm_handle(lcm), 0);
    assert_int_equal(got, 1);
    assert_int_equal(received.utime, s.utime);
    assert_int_equal(received.seq, 42);
    assert_int_equal(received.num_joints, 2);
    assert_string_equal(received.joint_name[1], "joint_two_name");
    assert_true(received.position[1] == 0.2 && received.velocity[1] == -1.5);
    assert_true(isnan(received.current[1]) && received.current[0] == 2.5);
    assert_true(received.applied[1] == 23.0);
    assert_int_equal(received.num_strain, 3);
    assert_true(received.strain[2] == 2e-6 && received.force[0] == -9.81);
    assert_true(received.num_aux == 2 && received.aux[0] == 0.25 && received.aux[1] == -1e-3);
    assert_int_equal(received.command_seq, 41);
    assert_int_equal(received.fault, RIG_STATE_T_FAULT_COMMAND_STALE | RIG_STATE_T_FAULT_DRIVE);
    assert_int_equal(received.fault_node, 3);
    assert_string_equal(received.fault_reason, "node 3: EMCY 0x5000 (device hardware)");
    assert_string_equal(received.second_source, "controller pid 4242 id 5f3a9c0112ab34cd");
    assert_int_equal(received.num_refused, 2);
    assert_string_equal(received.refused[1].channel, "RIG_FORCE");
    assert_true(received.refused[0].unauthenticated == 10 && received.refused[0].forged == 11 &&
                received.refused[0].replayed == 12 && received.refused[0].malformed == 13 &&
                received.refused[0].foreign == 14 && received.refused[1].foreign == (int64_t)1 << 44);
    rig_state_t_decode_cleanup(&received);
    memset(&received, 0, sizeof received);
    rig_state_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
}

/* lcm-gen's encoder's bytes decode with ours to the same values, and back to the same bytes. */
static void state_decode_matches_lcmgen(void **unused)
{
    msg_state_t s = sample_state(), d;
    uint8_t ours[MSG_MAX_BYTES], theirs[MSG_MAX_BYTES], again[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, ours, sizeof ours);
    rig_state_t ref;
    assert_true(rig_state_t_decode(ours, 0, n, &ref) == n);
    int m = rig_state_t_encode(theirs, 0, sizeof theirs, &ref);
    rig_state_t_decode_cleanup(&ref);
    assert_int_equal(m, n);
    assert_memory_equal(ours, theirs, (size_t)n);
    assert_int_equal(msg_state_decode(&d, theirs, m), 0);
    assert_int_equal(msg_state_encode(&d, again, sizeof again), n);
    assert_memory_equal(again, theirs, (size_t)n);
    assert_string_equal(d.joint_name[0], "R1");
    assert_string_equal(d.fault_reason, s.fault_reason);
    /* a reason longer than our capacity is refused, not cut */
    char longer[MSG_REASON_LEN + 1];
    memset(longer, 'x', MSG_REASON_LEN);
    longer[MSG_REASON_LEN] = 0;
    assert_true(rig_state_t_decode(ours, 0, n, &ref) == n);
    char *kept = ref.fault_reason;
    ref.fault_reason = longer;
    m = rig_state_t_encode(theirs, 0, sizeof theirs, &ref);
    ref.fault_reason = kept;
    rig_state_t_decode_cleanup(&ref);
    assert_true(m > n);
    assert_int_equal(msg_state_decode(&d, theirs, m), -1);
}

static void command_and_target_round_trip(void **unused)
{
    msg_command_t c = { .utime = 7,
                        .seq = 8,
                        .state_seq = 6,
                        .mode = RIG_COMMAND_T_MODE_VOLTAGE,
                        .num_joints = 1,
                        .value = { -3.25 } },
                  dc;
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_command_encode(&c, buf, sizeof buf);
    rig_command_t ref;
    assert_true(rig_command_t_decode(buf, 0, n, &ref) == n);
    assert_true(ref.state_seq == 6 && ref.mode == RIG_COMMAND_T_MODE_VOLTAGE && ref.value[0] == -3.25);
    rig_command_t_decode_cleanup(&ref);
    assert_int_equal(msg_command_decode(&dc, buf, n), 0);
    assert_memory_equal(&dc, &c, offsetof(msg_command_t, value) + sizeof(double));

    msg_joint_target_t t = { .utime = 100000,
                             .seq = 3,
                             .next_utime = 110000,
                             .num_joints = 1,
                             .position = { 0.17 },
                             .acceleration = { -2.5 },
                             .velocity = { NAN } },
                       dt;
    n = msg_joint_target_encode(&t, buf, sizeof buf);
    rig_joint_target_t rt;
    assert_true(rig_joint_target_t_decode(buf, 0, n, &rt) == n);
    assert_true(rt.position[0] == 0.17 && isnan(rt.velocity[0]) && rt.next_utime == 110000);
    double rt_acceleration = rt.acceleration[0];
    rig_joint_target_t_decode_cleanup(&rt);
    assert_int_equal(msg_joint_target_decode(&dt, buf, n), 0);
    assert_true(dt.utime == 100000 && dt.next_utime == 110000 && dt.position[0] == 0.17 && isnan(dt.velocity[0]));
    assert_true(dt.acceleration[0] == -2.5 && rt_acceleration == -2.5);
}

/* Every truncation, a foreign type and an oversize count are refused, never read past. */
static void decode_refuses_bad_input(void **unused)
{
    msg_state_t s = sample_state(), d;
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    for (int len = 0; len < n; len++) assert_int_equal(msg_state_decode(&d, buf, len), -1);
    msg_command_t c;
    assert_int_equal(msg_command_decode(&c, buf, n), -1); /* a state is not a command */
    uint8_t longer[MSG_MAX_BYTES + 8];
    memcpy(longer, buf, (size_t)n);
    assert_int_equal(msg_state_decode(&d, longer, n + 1), -1); /* trailing bytes */

    rig_command_t big = { .num_joints = MSG_MAX_JOINTS + 1 };
    double values[MSG_MAX_JOINTS + 1] = { 0 };
    big.value = values;
    n = rig_command_t_encode(buf, 0, sizeof buf, &big);
    assert_true(n > 0);
    assert_int_equal(msg_command_decode(&c, buf, n), -1);
    msg_command_t over = { .num_joints = MSG_MAX_JOINTS + 1 };
    assert_int_equal(msg_command_encode(&over, buf, sizeof buf), -1);
    assert_int_equal(msg_state_encode(&s, buf, 10), -1); /* buffer too small */
}

/* Big-endian writers for hand-made datagrams (the layout lcm-gen encodes). */
static int put64(uint8_t *b, int64_t v)
{
    for (int i = 0; i < 8; i++) b[i] = (uint8_t)((uint64_t)v >> (56 - 8 * i));
    return 8;
}
static int put32(uint8_t *b, int32_t v)
{
    for (int i = 0; i < 4; i++) b[i] = (uint8_t)((uint32_t)v >> (24 - 8 * i));
    return 4;
}

/* Issue 12, D1: the 33-byte RIG_OPERATOR (fingerprint, utime 0, seq 0, action 5, then the law
 * string's length -1) that lcm-gen's decoder takes to malloc(-1) and a crash; a law without its
 * NUL; a length of 2^31 - 1. Refused, the output untouched; a good one decodes. */
static void operator_decode_refuses_hostile_lengths(void **unused)
{
    uint8_t b[64];
    int n = 0;
    n += put64(b + n, __rig_operator_t_get_hash());
    n += put64(b + n, 0);
    n += put64(b + n, 0);
    b[n++] = RIG_OPERATOR_T_ACTION_SELECT_LAW;
    int at_length = n;
    n += put32(b + n, -1);
    assert_int_equal(n, 29); /* the issue says 33 bytes: these 29 and 4 of the string's */
    memcpy(b + n, "prob", 4);
    msg_operator_t o, before;
    memset(&o, 0x5a, sizeof o);
    before = o;
    assert_int_equal(msg_operator_decode(&o, b, n), -1);
    assert_int_equal(msg_operator_decode(&o, b, n + 4), -1);
    put32(b + at_length, INT32_MAX);
    assert_int_equal(msg_operator_decode(&o, b, n), -1);
    /* "alpha" without its NUL: length 5 */
    put32(b + at_length, 5);
    memcpy(b + n, "alpha", 5);
    assert_int_equal(msg_operator_decode(&o, b, n + 5), -1);
    /* two strings in one (an inner NUL) */
    put32(b + at_length, 6);
    memcpy(b + n, "al\0ha", 6);
    assert_int_equal(msg_operator_decode(&o, b, n + 6), -1);
    /* longer than the capacity */
    put32(b + at_length, MSG_LAW_LEN + 1);
    memset(b + n, 'x', MSG_LAW_LEN);
    b[n + MSG_LAW_LEN] = '\0';
    assert_int_equal(msg_operator_decode(&o, b, n + MSG_LAW_LEN + 1), -1);
    assert_memory_equal(&o, &before, sizeof o);
    /* the real thing, as rig-operator encodes it, and every cut of it refused */
    rig_operator_t ref = { .utime = 123, .seq = 7, .action = RIG_OPERATOR_T_ACTION_SELECT_LAW, .law = "alpha" };
    uint8_t good[64];
    int len = rig_operator_t_encode(good, 0, sizeof good, &ref);
    assert_true(len > 0);
    for (int cut = 0; cut < len; cut++) assert_int_equal(msg_operator_decode(&o, good, cut), -1);
    assert_memory_equal(&o, &before, sizeof o);
    good[len] = 0;
    assert_int_equal(msg_operator_decode(&o, good, len + 1), -1); /* a byte too many */
    assert_int_equal(msg_operator_decode(&o, good, len), 0);
    assert_int_equal(o.utime, 123);
    assert_int_equal(o.seq, 7);
    assert_int_equal(o.action, RIG_OPERATOR_T_ACTION_SELECT_LAW);
    assert_string_equal(o.law, "alpha");
}

/* D2: RIG_FORCE with a name length of -1, num_values 2^31 - 1 or -1, more values than a model
 * takes. Refused, the output untouched; lcm-gen's encoding of a good one decodes to its values. */
static void force_decode_refuses_hostile_lengths(void **unused)
{
    uint8_t b[256];
    int n = 0;
    n += put64(b + n, __rig_force_t_get_hash());
    n += put64(b + n, 1000);
    n += put64(b + n, 1);
    int at_count = n;
    n += put32(b + n, 1);
    int at_name = n;
    n += put32(b + n, -1);
    msg_force_t f, before;
    memset(&f, 0x5a, sizeof f);
    before = f;
    assert_int_equal(msg_force_decode(&f, b, n + 8), -1);
    put32(b + at_name, 6);
    memcpy(b + at_name + 4, "tip_x", 6);
    int full = at_name + 4 + 6;
    full += put64(b + full, 0x4000000000000000); /* 2.0 */
    const int32_t counts[] = { INT32_MAX, -1, MSG_MAX_FORCES + 1 };
    for (int i = 0; i < 3; i++) {
        put32(b + at_count, counts[i]);
        assert_int_equal(msg_force_decode(&f, b, full), -1);
    }
    assert_memory_equal(&f, &before, sizeof f);
    put32(b + at_count, 1);
    assert_int_equal(msg_force_decode(&f, b, full), 0);
    assert_int_equal(f.num_values, 1);
    assert_string_equal(f.name[0], "tip_x");
    assert_true(f.value[0] == 2.0);

    char *names[2] = { "X_F", "Z_F" };
    double values[2] = { 1.5, -3.25 };
    rig_force_t ref = { .utime = 5, .seq = 6, .num_values = 2, .name = names, .value = values };
    uint8_t good[256];
    int len = rig_force_t_encode(good, 0, sizeof good, &ref);
    assert_true(len > 0);
    for (int cut = 0; cut < len; cut++) assert_int_equal(msg_force_decode(&f, good, cut), -1);
    assert_int_equal(msg_force_decode(&f, good, len), 0);
    assert_int_equal(f.num_values, 2);
    assert_string_equal(f.name[1], "Z_F");
    assert_true(f.value[0] == 1.5 && f.value[1] == -3.25);
}

/* D3: a state refused half-way (cut short after its positions) leaves the caller's state as it
 * was: nothing of it reaches the state until the whole message is valid. */
static void refused_state_changes_nothing(void **unused)
{
    msg_state_t s = sample_state(), live, before;
    uint8_t buf[MSG_MAX_BYTES];
    int len = msg_state_encode(&s, buf, sizeof buf);
    assert_true(len > 0);
    assert_int_equal(msg_state_decode(&live, buf, len), 0);
    before = live;
    s.position[0] = 1.0;
    s.seq = 43;
    len = msg_state_encode(&s, buf, sizeof buf);
    for (int cut = 0; cut < len; cut++) {
        assert_int_equal(msg_state_decode(&live, buf, cut), -1);
        assert_memory_equal(&live, &before, sizeof live);
    }
    msg_command_t c = { .utime = 1, .seq = 2, .state_seq = 3, .mode = 1, .num_joints = 1, .value = { 4.0 } }, got_c;
    memset(&got_c, 0x5a, sizeof got_c);
    msg_command_t was = got_c;
    len = msg_command_encode(&c, buf, sizeof buf);
    for (int cut = 0; cut < len; cut++) assert_int_equal(msg_command_decode(&got_c, buf, cut), -1);
    assert_memory_equal(&got_c, &was, sizeof got_c);
}

/* RIG_STATUS as the controller publishes it (lcm-gen's encoder, a rig_status_t pointing at the
 * law's names) decodes with ours to the same fields, and ours encodes back to the same bytes;
 * lcm-gen's decoder reads ours the same. */
static void status_decode_matches_lcmgen(void **unused)
{
    static const char *const names[] = { "engaged", "time_above_continuous_s", "x" };
    double values[] = { 1.0, NAN, -2.5e-3 };
    rig_status_t ref = { .utime = 123456,
                         .seq = 7,
                         .mode = RIG_STATUS_T_MODE_ENABLED,
                         .law = "cascade",
                         .fault = RIG_STATUS_T_FAULT_PLANT,
                         .last_state_seq = 99,
                         .rejected_state = 1,
                         .rejected_target = 2,
                         .rejected_operator = 3,
                         .probe_accepted = 4,
                         .probe_unsigned = 5,
                         .probe_forged = 6,
                         .probe_replayed = 7,
                         .missed_states = 8,
                         .lateness = { 1000, 10, 20, 30, 40 },
                         .compute = { 1000, 1, 2, 3, 4 },
                         .missed_deadlines = 9,
                         .num_values = 3,
                         .value_name = (char **)names,
                         .value = values,
                         .plant = "plant pid 7 id 0123456789abcdef",
                         .second_source = "",
                         .num_refused = 1,
                         .refused = &(rig_refused_t){ .channel = "RIG_STATE", .forged = 3, .foreign = 1 },
                         .num_records = 2,
                         .records = (rig_record_health_t[]){ { .utime = 5,
                                                               .seq = 1,
                                                               .process = "controller",
                                                               .ring_bytes = 1 << 20,
                                                               .high_water = 65536,
                                                               .events = 40,
                                                               .overflows = 11,
                                                               .overflow_channel = "RIG_COMMAND",
                                                               .overflow_first_seq = 30,
                                                               .overflow_last_seq = 41,
                                                               .write_error = "",
                                                               .failed_channel = "",
                                                               .failed_seq = -1,
                                                               .unwritten = 0 },
                                                             { .utime = 6,
                                                               .seq = 2,
                                                               .process = "plant pid 7 id 0123456789abcdef",
                                                               .ring_bytes = 4096,
                                                               .high_water = 4000,
                                                               .events = 3568,
                                                               .overflows = 0,
                                                               .overflow_channel = "",
                                                               .overflow_first_seq = -1,
                                                               .overflow_last_seq = -1,
                                                               .write_error = "No space left on device",
                                                               .failed_channel = "RIG_STATE",
                                                               .failed_seq = 3649,
                                                               .unwritten = 12 } } };
    uint8_t theirs[MSG_MAX_BYTES], ours[MSG_MAX_BYTES];
    int n = rig_status_t_encode(theirs, 0, sizeof theirs, &ref);
    assert_true(n > 0);
    msg_status_t d;
    assert_int_equal(msg_status_decode(&d, theirs, n), 0);
    assert_true(d.utime == 123456 && d.seq == 7 && d.mode == RIG_STATUS_T_MODE_ENABLED);
    assert_string_equal(d.law, "cascade");
    assert_true(d.fault == RIG_STATUS_T_FAULT_PLANT && d.last_state_seq == 99 && d.rejected_state == 1);
    assert_true(d.rejected_target == 2 && d.rejected_operator == 3 && d.probe_accepted == 4);
    assert_true(d.probe_unsigned == 5 && d.probe_forged == 6 && d.probe_replayed == 7 && d.missed_states == 8);
    assert_true(d.lateness.count == 1000 && d.lateness.p50 == 10 && d.lateness.max == 40 && d.compute.p999 == 3);
    assert_true(d.missed_deadlines == 9 && d.num_values == 3);
    assert_string_equal(d.value_name[1], "time_above_continuous_s");
    assert_true(d.value[0] == 1.0 && isnan(d.value[1]) && d.value[2] == -2.5e-3);
    assert_string_equal(d.plant, "plant pid 7 id 0123456789abcdef");
    assert_true(d.num_refused == 1 && !strcmp(d.refused[0].channel, "RIG_STATE"));
    assert_true(d.refused[0].count[SEAL_FORGED] == 3 && d.refused[0].count[SEAL_FOREIGN] == 1);
    assert_true(d.num_records == 2 && d.records[0].high_water == 65536 && d.records[0].overflows == 11);
    assert_string_equal(d.records[0].overflow_channel, "RIG_COMMAND");
    assert_true(d.records[0].overflow_first_seq == 30 && d.records[0].overflow_last_seq == 41);
    assert_string_equal(d.records[1].process, "plant pid 7 id 0123456789abcdef");
    assert_string_equal(d.records[1].write_error, "No space left on device");
    assert_string_equal(d.records[1].failed_channel, "RIG_STATE");
    assert_true(d.records[1].failed_seq == 3649 && d.records[1].unwritten == 12 && d.records[1].events == 3568);
    assert_int_equal(msg_status_encode(&d, ours, sizeof ours), n);
    assert_memory_equal(ours, theirs, (size_t)n);
    rig_status_t back;
    assert_int_equal(rig_status_t_decode(ours, 0, n, &back), n);
    assert_true(back.missed_deadlines == 9 && back.compute.p999 == 3 && !strcmp(back.value_name[2], "x"));
    rig_status_t_decode_cleanup(&back);
    /* more values than the capacity: refused, not cut */
    const char *many_names[MSG_MAX_VALUES + 1];
    double many[MSG_MAX_VALUES + 1] = { 0 };
    for (int i = 0; i <= MSG_MAX_VALUES; i++) many_names[i] = "v";
    ref.num_values = MSG_MAX_VALUES + 1, ref.value_name = (char **)many_names, ref.value = many;
    n = rig_status_t_encode(theirs, 0, sizeof theirs, &ref);
    char why[ERR_LEN];
    assert_int_equal(msg_status_decode_why(&d, theirs, n, why), -1);
    assert_non_null(strstr(why, "num_values: count 9 outside 0..8"));
}

/* RIG_RECORD: lcm-gen's bytes decode with ours to the same fields and encode back to them; cut
 * anywhere, or a string longer than its capacity, refused with the output untouched. */
static void record_health_matches_lcmgen(void **unused)
{
    rig_record_health_t ref = { .utime = 1000000,
                                .seq = 3,
                                .process = "teleop",
                                .ring_bytes = 4096,
                                .high_water = 4096,
                                .events = 17,
                                .overflows = 5,
                                .overflow_channel = "X_RIG_PROBE_TARGET",
                                .overflow_first_seq = 17,
                                .overflow_last_seq = 21,
                                .write_error = "",
                                .failed_channel = "",
                                .failed_seq = -1,
                                .unwritten = 0 };
    uint8_t theirs[1024], ours[1024];
    int n = rig_record_health_t_encode(theirs, 0, sizeof theirs, &ref);
    assert_true(n > 0);
    msg_record_health_t d;
    assert_int_equal(msg_record_health_decode(&d, theirs, n), 0);
    assert_true(d.utime == 1000000 && d.seq == 3 && d.ring_bytes == 4096 && d.high_water == 4096 && d.events == 17);
    assert_true(d.overflows == 5 && d.overflow_first_seq == 17 && d.overflow_last_seq == 21 && d.failed_seq == -1);
    assert_string_equal(d.process, "teleop");
    assert_string_equal(d.overflow_channel, "X_RIG_PROBE_TARGET");
    assert_int_equal(msg_record_health_encode(&d, ours, sizeof ours), n);
    assert_memory_equal(ours, theirs, (size_t)n);
    msg_record_health_t was;
    memset(&was, 0x5a, sizeof was);
    d = was;
    for (int cut = 0; cut < n; cut++) assert_int_equal(msg_record_health_decode(&d, theirs, cut), -1);
    assert_memory_equal(&d, &was, sizeof d);
    char long_error[MSG_ERROR_LEN + 1];
    memset(long_error, 'e', sizeof long_error - 1);
    long_error[MSG_ERROR_LEN] = '\0'; /* MSG_ERROR_LEN characters: one more than the capacity holds */
    ref.write_error = long_error;
    n = rig_record_health_t_encode(theirs, 0, sizeof theirs, &ref);
    char why[ERR_LEN];
    assert_int_equal(msg_record_health_decode_why(&d, theirs, n, why), -1);
    assert_non_null(strstr(why, "write_error: string length 65 outside 1..64"));
    /* from a record's counters: what record_stats says, field by field */
    record_stats_t st = { .events = 9,
                          .high_water = 100,
                          .capacity = 8192,
                          .overflows = 2,
                          .lost_first_seq = 4,
                          .lost_last_seq = 6,
                          .lost_channel = "RIG_STATE",
                          .write_errno = ENOSPC,
                          .write_error = "No space left on device",
                          .failed_at = 9,
                          .failed_channel = "RIG_STATE",
                          .failed_seq = 11,
                          .unwritten = 3 };
    msg_record_health(&d, &st, "plant", 77);
    assert_true(d.utime == 77 && d.events == 9 && d.ring_bytes == 8192 && d.overflows == 2 && d.unwritten == 3);
    assert_true(d.overflow_first_seq == 4 && d.overflow_last_seq == 6 && d.failed_seq == 11);
    assert_string_equal(d.write_error, strerror(ENOSPC));
    assert_string_equal(d.failed_channel, "RIG_STATE");
}

/* RIG_PROBE_TARGET straight into lcm-gen's struct: the same fields as lcm-gen's decoder, the MAC
 * included; cut or lengthened by a byte, refused. */
static void probe_target_decode_matches_lcmgen(void **unused)
{
    rig_probe_target_t m = {
        .utime = 5, .seq = 6, .psi = 0.1, .theta = -0.2, .phi = NAN, .contact_force = 4.5, .engage = 1, .next_utime = -1
    };
    for (int i = 0; i < 32; i++) m.mac[i] = (uint8_t)(i * 37);
    uint8_t buf[256];
    int n = rig_probe_target_t_encode(buf, 0, sizeof buf, &m);
    rig_probe_target_t ref, d;
    assert_int_equal(rig_probe_target_t_decode(buf, 0, n, &ref), n);
    assert_int_equal(msg_probe_target_decode(&d, buf, n), 0);
    assert_true(d.utime == ref.utime && d.seq == ref.seq && d.psi == ref.psi && d.theta == ref.theta);
    assert_true(isnan(d.phi) && d.contact_force == ref.contact_force && d.engage == 1 && d.next_utime == -1);
    assert_memory_equal(d.mac, ref.mac, sizeof d.mac);
    char why[ERR_LEN];
    rig_probe_target_t kept = d;
    assert_int_equal(msg_probe_target_decode_why(&d, buf, n - 1, why), -1);
    assert_non_null(strstr(why, "mac: 32 bytes for 32 byte, 31 left"));
    buf[n] = 0;
    assert_int_equal(msg_probe_target_decode_why(&d, buf, n + 1, why), -1);
    assert_string_equal(why, "end: 1 bytes after the message (at byte 97 of 98)");
    assert_memory_equal(&d, &kept, sizeof d);
}

/* WHY is FMT with its arguments (the message's length). */
__attribute__((format(printf, 2, 3))) static void assert_why(const char *why, const char *fmt, ...)
{
    char want[ERR_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(want, sizeof want, fmt, ap);
    va_end(ap);
    assert_string_equal(why, want);
}

/* What a refusal says: the field, the cause, the byte (the log tools print it, issue 12 D8). */
static void decode_says_why(void **unused)
{
    msg_state_t s = sample_state(), d;
    uint8_t buf[MSG_MAX_BYTES];
    int n = msg_state_encode(&s, buf, sizeof buf);
    char why[ERR_LEN];
    put32(buf + 25, -1); /* num_joints, after fingerprint, utime, seq and backend */
    assert_int_equal(msg_state_decode_why(&d, buf, n, why), -1);
    assert_why(why, "num_joints: count -1 outside 0..8 (at byte 25 of %d)", n);
    put32(buf + 25, 2);
    put32(buf + 29, 0x7fffffff); /* joint_name[0]'s length */
    assert_int_equal(msg_state_decode_why(&d, buf, n, why), -1);
    assert_why(why, "joint_name: string length 2147483647 outside 1..16 (at byte 29 of %d)", n);
    put32(buf + 29, 3);
    buf[35] = 'x'; /* "R1" without its NUL */
    assert_int_equal(msg_state_decode_why(&d, buf, n, why), -1);
    assert_why(why, "joint_name: string of 3 bytes without its NUL (at byte 29 of %d)", n);
    buf[35] = '\0';
    buf[34] = '\0'; /* "R" then two NULs */
    assert_int_equal(msg_state_decode_why(&d, buf, n, why), -1);
    assert_why(why, "joint_name: string of 3 bytes with a NUL inside (at byte 29 of %d)", n);
    buf[34] = '1';
    assert_int_equal(msg_state_decode_why(&d, buf, n, why), 0);
    msg_command_t c;
    assert_int_equal(msg_command_decode_why(&c, buf, n, why), -1); /* a state is not a command */
    assert_non_null(strstr(why, "fingerprint: 0x"));
    assert_non_null(strstr(why, ", not this type's 0x"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(state_round_trip_memq),
        cmocka_unit_test(state_decode_matches_lcmgen),
        cmocka_unit_test(command_and_target_round_trip),
        cmocka_unit_test(decode_refuses_bad_input),
        cmocka_unit_test(operator_decode_refuses_hostile_lengths),
        cmocka_unit_test(force_decode_refuses_hostile_lengths),
        cmocka_unit_test(refused_state_changes_nothing),
        cmocka_unit_test(status_decode_matches_lcmgen),
        cmocka_unit_test(record_health_matches_lcmgen),
        cmocka_unit_test(probe_target_decode_matches_lcmgen),
        cmocka_unit_test(decode_says_why),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
