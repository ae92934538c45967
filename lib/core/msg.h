/* msg.h - the messages the 1 kHz loops handle (RIG_STATE, RIG_COMMAND, RIG_JOINT_TARGET) in fixed-capacity structs,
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
#include "rig_joint_target_t.h"
#include "rig_operator_t.h"
#include "rig_refused_t.h"
#include "rig_state_t.h"

#define MSG_MAX_JOINTS LIMIT_JOINTS
#define MSG_MAX_SENSORS LIMIT_SENSORS
#define MSG_NAME_LEN 16
#define MSG_REASON_LEN 160 /* RIG_STATE.fault_reason, with its NUL */
#define MSG_MAX_BYTES 2048
#define MSG_SOURCE_LEN SEAL_NAME_LEN /* RIG_STATE.second_source */
#define MSG_MAX_REFUSED SEAL_NUM_CHANNELS
#define MSG_CHANNEL_LEN 24

/* rig.refused_t: COUNT in the order of seal_reason_t (unauthenticated, forged, replayed,
 * malformed, foreign), as the type lists them. */
typedef struct {
    char channel[MSG_CHANNEL_LEN];
    int64_t count[SEAL_REASONS];
} msg_refused_t;

typedef struct {
    int64_t utime, seq;
    int8_t backend;
    int32_t num_joints;
    char joint_name[MSG_MAX_JOINTS][MSG_NAME_LEN];
    double position[MSG_MAX_JOINTS], velocity[MSG_MAX_JOINTS], effort[MSG_MAX_JOINTS], current[MSG_MAX_JOINTS];
    int8_t applied_mode;
    double applied[MSG_MAX_JOINTS];
    int32_t num_strain;
    double strain[MSG_MAX_SENSORS];
    int32_t num_force;
    double force[MSG_MAX_SENSORS];
    int32_t num_aux;
    double aux[MSG_MAX_SENSORS];
    int64_t command_seq;
    int32_t fault;
    int32_t fault_node;
    char fault_reason[MSG_REASON_LEN];
    char second_source[MSG_SOURCE_LEN];
    int32_t num_refused;
    msg_refused_t refused[MSG_MAX_REFUSED];
} msg_state_t;

typedef struct {
    int64_t utime, seq, state_seq;
    int8_t mode;
    int32_t num_joints;
    double value[MSG_MAX_JOINTS];
} msg_command_t;

typedef struct {
    int64_t utime, seq, next_utime;
    int32_t num_joints;
    double position[MSG_MAX_JOINTS], velocity[MSG_MAX_JOINTS], acceleration[MSG_MAX_JOINTS];
} msg_joint_target_t;

/* RIG_OPERATOR and RIG_FORCE, decoded here rather than by lcm-gen 1.3.1's decoders, which trust
 * the signed lengths of a datagram (malloc(-1), then memcpy) and its strings' terminators. */
#define MSG_LAW_LEN 32 /* RIG_OPERATOR.law, with its NUL */
#define MSG_MAX_FORCES LIMIT_FORCES
#define MSG_FORCE_NAME_LEN 32

typedef struct {
    int64_t utime, seq;
    int8_t action;
    char law[MSG_LAW_LEN];
} msg_operator_t;

typedef struct {
    int64_t utime, seq;
    int32_t num_values;
    char name[MSG_MAX_FORCES][MSG_FORCE_NAME_LEN];
    double value[MSG_MAX_FORCES];
} msg_force_t;

/* Fills OUT with SEAL's counts for the N channel kinds KINDS (the channels a process listens to);
 * returns N. */
int msg_refused_from_seal(msg_refused_t *out, const seal_t *seal, const seal_channel_t *kinds, int n);
/* lcm-gen's view of N refusals (pointing into R), for its encoders, which allocate nothing. */
void msg_refused_lcm(rig_refused_t *view, const msg_refused_t *r, int n);

/* Return the encoded length, or -1 if BUF is too small or a count exceeds the capacity. */
int msg_state_encode(const msg_state_t *s, void *buf, int maxlen);
int msg_command_encode(const msg_command_t *c, void *buf, int maxlen);
int msg_joint_target_encode(const msg_joint_target_t *t, void *buf, int maxlen);
/* Return 0, or -1 for a wrong fingerprint, a truncated or overlong buffer, a count or string
 * length outside the capacity, or a string without its terminator. The whole message is
 * checked before any of it is written to the output: on -1 the output is as it was. */
int msg_state_decode(msg_state_t *s, const void *buf, int len);
int msg_command_decode(msg_command_t *c, const void *buf, int len);
int msg_joint_target_decode(msg_joint_target_t *t, const void *buf, int len);
int msg_operator_decode(msg_operator_t *o, const void *buf, int len);
int msg_force_decode(msg_force_t *f, const void *buf, int len);

#endif
