/* msg.h - every rig message (RIG_STATE, RIG_COMMAND, RIG_JOINT_TARGET, RIG_OPERATOR, RIG_FORCE, RIG_STATUS,
 * RIG_PROBE_TARGET, RIG_RECORD) in fixed-capacity structs,
 * encoded and decoded without allocation. lcm-gen's C decoders malloc every array, which the
 * 1 kHz path must not do; these produce the same bytes (the wire format is lcm-gen's: the
 * round-trip unit test holds them to it) and check the type fingerprint. */
#ifndef HILRIG_MSG_H
#define HILRIG_MSG_H

#include <stdint.h>
#include "core/limits.h"
#include "core/seal.h"
#include "rig_command_t.h"
#include "rig_force_t.h"
#include "rig_hello_t.h"
#include "rig_joint_target_t.h"
#include "rig_operator_t.h"
#include "rig_probe_target_t.h"
#include "rig_record_health_t.h"
#include "rig_refused_t.h"
#include "rig_state_t.h"
#include "rig_status_t.h"
#include "core/err.h"

#define MSG_MAX_JOINTS LIMIT_JOINTS
#define MSG_MAX_SENSORS LIMIT_SENSORS
#define MSG_NAME_LEN 16
#define MSG_REASON_LEN 160           /* RIG_STATE.fault_reason, with its NUL */
#define MSG_MAX_BYTES 4096           /* the longest message: a RIG_STATUS full to every capacity is about 2.5 kB */
#define MSG_SOURCE_LEN SEAL_NAME_LEN /* RIG_STATE.second_source, RIG_STATUS.plant, .second_source */
#define MSG_MAX_REFUSED SEAL_NUM_CHANNELS
#define MSG_CHANNEL_LEN 24

/* rig.refused_t: COUNT in the order of seal_reason_t (unauthenticated, forged, replayed,
 * malformed, foreign), as the type lists them. */
typedef struct {
    char channel[MSG_CHANNEL_LEN];
    int64_t count[SEAL_REASONS];
} msg_refused_t;

/* Fills OUT with SEAL's counts for the N channel kinds KINDS (the channels a process listens to);
 * returns N. */
int msg_refused_from_seal(msg_refused_t *out, const seal_t *seal, const seal_channel_t *kinds, int n);
/* lcm-gen's view of N refusals (pointing into R), for its encoders, which allocate nothing. */
void msg_refused_lcm(rig_refused_t *view, const msg_refused_t *r, int n);

/* A message's fields in wire order (its .lcm file's), one line each: msg.c makes the decoder and
 * the encoder from the same list as the struct, so a field added to the .lcm file is one line
 * here. The kinds, each a macro the list is given:
 *   SCALAR(type, name)              int8_t, int32_t, int64_t or double
 *   STRING(name, cap)               char name[cap], with its NUL
 *   STRUCT(type, name)              a nested type without arrays (rig_timing_t)
 *   COUNT(name, cap)                int32_t, the length of the arrays after it, 0 to cap
 *   DOUBLES(name, count, cap)       double name[count]
 *   STRINGS(name, count, cap, len)  string name[count], each in char[len]
 *   STRUCTS(kind, name, count, cap) rig.KIND_t name[count], each a msg_KIND_t (msg.c reads it, and
 *                                   msg_KIND_lcm gives lcm-gen's view of it) */
#define MSG_STATE_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int8_t, backend) \
    COUNT(num_joints, MSG_MAX_JOINTS) \
    STRINGS(joint_name, num_joints, MSG_MAX_JOINTS, MSG_NAME_LEN) \
    DOUBLES(position, num_joints, MSG_MAX_JOINTS) \
    DOUBLES(velocity, num_joints, MSG_MAX_JOINTS) \
    DOUBLES(effort, num_joints, MSG_MAX_JOINTS) \
    DOUBLES(current, num_joints, MSG_MAX_JOINTS) \
    SCALAR(int8_t, applied_mode) \
    DOUBLES(applied, num_joints, MSG_MAX_JOINTS) \
    COUNT(num_strain, MSG_MAX_SENSORS) \
    DOUBLES(strain, num_strain, MSG_MAX_SENSORS) \
    COUNT(num_force, MSG_MAX_SENSORS) \
    DOUBLES(force, num_force, MSG_MAX_SENSORS) \
    COUNT(num_aux, MSG_MAX_SENSORS) \
    DOUBLES(aux, num_aux, MSG_MAX_SENSORS) \
    SCALAR(int64_t, command_seq) \
    SCALAR(int32_t, fault) \
    SCALAR(int32_t, fault_node) \
    STRING(fault_reason, MSG_REASON_LEN) \
    STRING(second_source, MSG_SOURCE_LEN) \
    COUNT(num_refused, MSG_MAX_REFUSED) \
    STRUCTS(refused, refused, num_refused, MSG_MAX_REFUSED)

/* The struct of a field list: every array at its capacity. */
#define MSG_MEMBER_SCALAR(type, name) type name;
#define MSG_MEMBER_STRING(name, cap) char name[cap];
#define MSG_MEMBER_STRUCT(type, name) type name;
#define MSG_MEMBER_COUNT(name, cap) int32_t name;
#define MSG_MEMBER_DOUBLES(name, count, cap) double name[cap];
#define MSG_MEMBER_STRINGS(name, count, cap, len) char name[cap][len];
#define MSG_MEMBER_STRUCTS(kind, name, count, cap) msg_##kind##_t name[cap];
#define MSG_MEMBERS(FIELDS) \
    FIELDS(MSG_MEMBER_SCALAR, MSG_MEMBER_STRING, MSG_MEMBER_STRUCT, MSG_MEMBER_COUNT, MSG_MEMBER_DOUBLES, \
           MSG_MEMBER_STRINGS, MSG_MEMBER_STRUCTS)

typedef struct {
    MSG_MEMBERS(MSG_STATE_FIELDS)
} msg_state_t;

#define MSG_COMMAND_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int64_t, state_seq) \
    SCALAR(int8_t, mode) \
    COUNT(num_joints, MSG_MAX_JOINTS) \
    DOUBLES(value, num_joints, MSG_MAX_JOINTS)

typedef struct {
    MSG_MEMBERS(MSG_COMMAND_FIELDS)
} msg_command_t;

#define MSG_JOINT_TARGET_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int64_t, next_utime) \
    COUNT(num_joints, MSG_MAX_JOINTS) \
    DOUBLES(position, num_joints, MSG_MAX_JOINTS) \
    DOUBLES(velocity, num_joints, MSG_MAX_JOINTS) \
    DOUBLES(acceleration, num_joints, MSG_MAX_JOINTS)

typedef struct {
    MSG_MEMBERS(MSG_JOINT_TARGET_FIELDS)
} msg_joint_target_t;

/* RIG_OPERATOR, RIG_FORCE and the rest, decoded here rather than by lcm-gen 1.3.1's decoders,
 * which trust the signed lengths of a datagram (malloc(-1), then memcpy) and its strings'
 * terminators. */
#define MSG_LAW_LEN 32 /* RIG_OPERATOR.law, with its NUL */
#define MSG_MAX_FORCES LIMIT_FORCES
#define MSG_FORCE_NAME_LEN 32

#define MSG_OPERATOR_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int8_t, action) \
    STRING(law, MSG_LAW_LEN)

typedef struct {
    MSG_MEMBERS(MSG_OPERATOR_FIELDS)
} msg_operator_t;

#define MSG_FORCE_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    COUNT(num_values, MSG_MAX_FORCES) \
    STRINGS(name, num_values, MSG_MAX_FORCES, MSG_FORCE_NAME_LEN) \
    DOUBLES(value, num_values, MSG_MAX_FORCES)

typedef struct {
    MSG_MEMBERS(MSG_FORCE_FIELDS)
} msg_force_t;

/* RIG_HELLO: every rig process to the others (lib/rig/peers.h). */
#define MSG_RIG_NAME_LEN 64
#define MSG_HOST_LEN 64
#define MSG_HELLO_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int8_t, role) \
    STRING(rig, MSG_RIG_NAME_LEN) \
    STRING(host, MSG_HOST_LEN) \
    SCALAR(int32_t, pid) \
    SCALAR(int64_t, started_us) \
    SCALAR(int8_t, lockstep) \
    SCALAR(int8_t, heard) \
    SCALAR(int8_t, stream) \
    SCALAR(int64_t, stream_from_us)

typedef struct {
    MSG_MEMBERS(MSG_HELLO_FIELDS)
} msg_hello_t;

/* RIG_RECORD (the plant's and teleop's), and an element of RIG_STATUS.records: a process's
 * record of what it publishes, from record_stats. */
#define MSG_PROCESS_LEN SEAL_NAME_LEN
#define MSG_ERROR_LEN 64
#define MSG_MAX_RECORDS 4 /* the controller's own, the plant's, teleop's, one more */
#define MSG_RECORD_HEALTH_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    STRING(process, MSG_PROCESS_LEN) \
    SCALAR(int64_t, ring_bytes) \
    SCALAR(int64_t, high_water) \
    SCALAR(int64_t, events) \
    SCALAR(int64_t, overflows) \
    STRING(overflow_channel, RECORD_MAX_CHANNEL + 1) \
    SCALAR(int64_t, overflow_first_seq) \
    SCALAR(int64_t, overflow_last_seq) \
    STRING(write_error, MSG_ERROR_LEN) \
    STRING(failed_channel, RECORD_MAX_CHANNEL + 1) \
    SCALAR(int64_t, failed_seq) \
    SCALAR(int64_t, unwritten)

typedef struct {
    MSG_MEMBERS(MSG_RECORD_HEALTH_FIELDS)
} msg_record_health_t;

/* H from the counters of the record ST of PROCESS, taken at UTIME (seq left as it is). */
void msg_record_health(msg_record_health_t *h, const record_stats_t *st, const char *process, int64_t utime);
/* lcm-gen's view of N of them (pointing into R), for its encoders. */
void msg_record_health_lcm(rig_record_health_t *view, const msg_record_health_t *r, int n);

/* RIG_STATUS, read by teleop and the log tools. */
#define MSG_MAX_VALUES LIMIT_VALUES
#define MSG_VALUE_NAME_LEN 32
#define MSG_STATUS_FIELDS(SCALAR, STRING, STRUCT, COUNT, DOUBLES, STRINGS, STRUCTS) \
    SCALAR(int64_t, utime) \
    SCALAR(int64_t, seq) \
    SCALAR(int8_t, mode) \
    STRING(law, MSG_LAW_LEN) \
    SCALAR(int32_t, fault) \
    SCALAR(int64_t, last_state_seq) \
    SCALAR(int64_t, rejected_state) \
    SCALAR(int64_t, rejected_target) \
    SCALAR(int64_t, rejected_operator) \
    SCALAR(int64_t, probe_accepted) \
    SCALAR(int64_t, probe_unsigned) \
    SCALAR(int64_t, probe_forged) \
    SCALAR(int64_t, probe_replayed) \
    SCALAR(int64_t, missed_states) \
    STRUCT(rig_timing_t, lateness) \
    STRUCT(rig_timing_t, compute) \
    SCALAR(int64_t, missed_deadlines) \
    COUNT(num_values, MSG_MAX_VALUES) \
    STRINGS(value_name, num_values, MSG_MAX_VALUES, MSG_VALUE_NAME_LEN) \
    DOUBLES(value, num_values, MSG_MAX_VALUES) \
    STRING(plant, MSG_SOURCE_LEN) \
    STRING(second_source, MSG_SOURCE_LEN) \
    COUNT(num_refused, MSG_MAX_REFUSED) \
    STRUCTS(refused, refused, num_refused, MSG_MAX_REFUSED) \
    COUNT(num_records, MSG_MAX_RECORDS) \
    STRUCTS(record_health, records, num_records, MSG_MAX_RECORDS)

typedef struct {
    MSG_MEMBERS(MSG_STATUS_FIELDS)
} msg_status_t;

/* Return the encoded length, or -1 if BUF is too small or a count exceeds the capacity. */
int msg_state_encode(const msg_state_t *s, void *buf, int maxlen);
int msg_command_encode(const msg_command_t *c, void *buf, int maxlen);
int msg_joint_target_encode(const msg_joint_target_t *t, void *buf, int maxlen);
int msg_operator_encode(const msg_operator_t *o, void *buf, int maxlen);
int msg_hello_encode(const msg_hello_t *h, void *buf, int maxlen);
int msg_force_encode(const msg_force_t *f, void *buf, int maxlen);
int msg_status_encode(const msg_status_t *s, void *buf, int maxlen);
int msg_record_health_encode(const msg_record_health_t *h, void *buf, int maxlen);
/* Return 0, or -1 for a wrong fingerprint, a truncated or overlong buffer, a count or string
 * length outside the capacity, or a string without its terminator. The whole message is
 * checked before any of it is written to the output: on -1 the output is as it was. */
int msg_state_decode(msg_state_t *s, const void *buf, int len);
int msg_command_decode(msg_command_t *c, const void *buf, int len);
int msg_joint_target_decode(msg_joint_target_t *t, const void *buf, int len);
int msg_operator_decode(msg_operator_t *o, const void *buf, int len);
int msg_hello_decode(msg_hello_t *h, const void *buf, int len);
int msg_force_decode(msg_force_t *f, const void *buf, int len);
int msg_status_decode(msg_status_t *s, const void *buf, int len);
int msg_record_health_decode(msg_record_health_t *h, const void *buf, int len);
/* RIG_PROBE_TARGET straight into lcm-gen's struct: it has no pointers to own, and the probe
 * link's code (core/link_auth.h) and probe_intake take that struct as it is. */
int msg_probe_target_decode(rig_probe_target_t *p, const void *buf, int len);

/* The same, saying in WHY (when not NULL) which field is wrong and how, e.g.
 * "joint_name: count -1 outside 0..8 (at byte 29)": for the tools, which name what they refuse. */
int msg_state_decode_why(msg_state_t *s, const void *buf, int len, char why[ERR_LEN]);
int msg_command_decode_why(msg_command_t *c, const void *buf, int len, char why[ERR_LEN]);
int msg_joint_target_decode_why(msg_joint_target_t *t, const void *buf, int len, char why[ERR_LEN]);
int msg_operator_decode_why(msg_operator_t *o, const void *buf, int len, char why[ERR_LEN]);
int msg_hello_decode_why(msg_hello_t *h, const void *buf, int len, char why[ERR_LEN]);
int msg_force_decode_why(msg_force_t *f, const void *buf, int len, char why[ERR_LEN]);
int msg_status_decode_why(msg_status_t *s, const void *buf, int len, char why[ERR_LEN]);
int msg_record_health_decode_why(msg_record_health_t *h, const void *buf, int len, char why[ERR_LEN]);
int msg_probe_target_decode_why(rig_probe_target_t *p, const void *buf, int len, char why[ERR_LEN]);

#endif
