#include "core/msg.h"
#include <stdio.h>
#include <string.h>

#define TAKE(call) \
    do { \
        int n_ = (call); \
        if (n_ < 0) return -1; \
        pos += n_; \
    } while (0)

static int fits(int32_t n, int cap) { return n >= 0 && n <= cap; }

_Static_assert(SEAL_REASONS == 5, "rig.refused_t has a count per seal_reason_t");

int msg_refused_from_seal(msg_refused_t *out, const seal_t *seal, const seal_channel_t *kinds, int n)
{
    for (int i = 0; i < n; i++) {
        snprintf(out[i].channel, MSG_CHANNEL_LEN, "%s", seal_channel_name(kinds[i]));
        memcpy(out[i].count, seal->refused[kinds[i]], sizeof out[i].count);
    }
    return n;
}

void msg_refused_lcm(rig_refused_t *view, const msg_refused_t *r, int n)
{
    for (int i = 0; i < n; i++)
        view[i] = (rig_refused_t){ .channel = (char *)r[i].channel,
                                   .unauthenticated = r[i].count[SEAL_UNSIGNED],
                                   .forged = r[i].count[SEAL_FORGED],
                                   .replayed = r[i].count[SEAL_REPLAYED],
                                   .malformed = r[i].count[SEAL_MALFORMED],
                                   .foreign = r[i].count[SEAL_FOREIGN] };
}

int msg_state_encode(const msg_state_t *s, void *buf, int maxlen)
{
    if (!fits(s->num_joints, MSG_MAX_JOINTS) || !fits(s->num_strain, MSG_MAX_SENSORS) ||
        !fits(s->num_force, MSG_MAX_SENSORS) || !fits(s->num_aux, MSG_MAX_SENSORS) ||
        !fits(s->num_refused, MSG_MAX_REFUSED))
        return -1;
    rig_refused_t refused[MSG_MAX_REFUSED];
    msg_refused_lcm(refused, s->refused, s->num_refused);
    char *names[MSG_MAX_JOINTS];
    for (int j = 0; j < s->num_joints; j++) names[j] = (char *)s->joint_name[j];
    /* lcm-gen's encoder allocates nothing: point its struct at our arrays */
    rig_state_t m = {
        .utime = s->utime,
        .seq = s->seq,
        .backend = s->backend,
        .num_joints = s->num_joints,
        .joint_name = names,
        .position = (double *)s->position,
        .velocity = (double *)s->velocity,
        .effort = (double *)s->effort,
        .current = (double *)s->current,
        .applied_mode = s->applied_mode,
        .applied = (double *)s->applied,
        .num_strain = s->num_strain,
        .strain = (double *)s->strain,
        .num_force = s->num_force,
        .force = (double *)s->force,
        .num_aux = s->num_aux,
        .aux = (double *)s->aux,
        .command_seq = s->command_seq,
        .fault = s->fault,
        .fault_node = s->fault_node,
        .fault_reason = (char *)s->fault_reason,
        .second_source = (char *)s->second_source,
        .num_refused = s->num_refused,
        .refused = refused,
    };
    return rig_state_t_encode(buf, 0, maxlen, &m);
}

int msg_command_encode(const msg_command_t *c, void *buf, int maxlen)
{
    if (!fits(c->num_joints, MSG_MAX_JOINTS)) return -1;
    rig_command_t m = {
        .utime = c->utime,
        .seq = c->seq,
        .state_seq = c->state_seq,
        .mode = c->mode,
        .num_joints = c->num_joints,
        .value = (double *)c->value,
    };
    return rig_command_t_encode(buf, 0, maxlen, &m);
}

static int check_hash(const void *buf, int len, int64_t expected)
{
    int64_t hash;
    if (__int64_t_decode_array(buf, 0, len, &hash, 1) < 0) return -1;
    return hash == expected ? 8 : -1;
}

/* A string as lcm encodes it: int32 length including the NUL, then the bytes; CAP bytes at OUT. */
static int decode_string(const void *buf, int offset, int maxlen, char *out, int cap)
{
    int32_t length;
    if (__int32_t_decode_array(buf, offset, maxlen, &length, 1) < 0) return -1;
    if (length < 1 || length > cap || length > maxlen - 4) return -1;
    const char *text = (const char *)buf + offset + 4;
    if (text[length - 1] != '\0' || memchr(text, '\0', (size_t)length - 1)) return -1; /* one string, ended */
    memcpy(out, text, (size_t)length);
    return 4 + length;
}

/* num_refused, then each rig.refused_t (no fingerprint of its own inside a message) */
static int decode_refused(const void *buf, int offset, int maxlen, int32_t *num, msg_refused_t *r)
{
    int pos = offset, len = offset + maxlen;
    TAKE(__int32_t_decode_array(buf, pos, len - pos, num, 1));
    if (!fits(*num, MSG_MAX_REFUSED)) return -1;
    for (int i = 0; i < *num; i++) {
        TAKE(decode_string(buf, pos, len - pos, r[i].channel, MSG_CHANNEL_LEN));
        TAKE(__int64_t_decode_array(buf, pos, len - pos, r[i].count, SEAL_REASONS));
    }
    return pos - offset;
}

static int decode_state(msg_state_t *s, const void *buf, int len)
{
    int pos = 0;
    TAKE(check_hash(buf, len, __rig_state_t_get_hash()));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &s->utime, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &s->seq, 1));
    TAKE(__int8_t_decode_array(buf, pos, len - pos, &s->backend, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->num_joints, 1));
    if (!fits(s->num_joints, MSG_MAX_JOINTS)) return -1;
    int nj = s->num_joints;
    for (int j = 0; j < nj; j++) TAKE(decode_string(buf, pos, len - pos, s->joint_name[j], MSG_NAME_LEN));
    TAKE(__double_decode_array(buf, pos, len - pos, s->position, nj));
    TAKE(__double_decode_array(buf, pos, len - pos, s->velocity, nj));
    TAKE(__double_decode_array(buf, pos, len - pos, s->effort, nj));
    TAKE(__double_decode_array(buf, pos, len - pos, s->current, nj));
    TAKE(__int8_t_decode_array(buf, pos, len - pos, &s->applied_mode, 1));
    TAKE(__double_decode_array(buf, pos, len - pos, s->applied, nj));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->num_strain, 1));
    if (!fits(s->num_strain, MSG_MAX_SENSORS)) return -1;
    TAKE(__double_decode_array(buf, pos, len - pos, s->strain, s->num_strain));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->num_force, 1));
    if (!fits(s->num_force, MSG_MAX_SENSORS)) return -1;
    TAKE(__double_decode_array(buf, pos, len - pos, s->force, s->num_force));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->num_aux, 1));
    if (!fits(s->num_aux, MSG_MAX_SENSORS)) return -1;
    TAKE(__double_decode_array(buf, pos, len - pos, s->aux, s->num_aux));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &s->command_seq, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->fault, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &s->fault_node, 1));
    TAKE(decode_string(buf, pos, len - pos, s->fault_reason, MSG_REASON_LEN));
    TAKE(decode_string(buf, pos, len - pos, s->second_source, MSG_SOURCE_LEN));
    TAKE(decode_refused(buf, pos, len - pos, &s->num_refused, s->refused));
    return pos == len ? 0 : -1;
}

static int decode_command(msg_command_t *c, const void *buf, int len)
{
    int pos = 0;
    TAKE(check_hash(buf, len, __rig_command_t_get_hash()));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &c->utime, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &c->seq, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &c->state_seq, 1));
    TAKE(__int8_t_decode_array(buf, pos, len - pos, &c->mode, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &c->num_joints, 1));
    if (!fits(c->num_joints, MSG_MAX_JOINTS)) return -1;
    TAKE(__double_decode_array(buf, pos, len - pos, c->value, c->num_joints));
    return pos == len ? 0 : -1;
}

int msg_joint_target_encode(const msg_joint_target_t *t, void *buf, int maxlen)
{
    if (!fits(t->num_joints, MSG_MAX_JOINTS)) return -1;
    rig_joint_target_t m = {
        .utime = t->utime,
        .seq = t->seq,
        .next_utime = t->next_utime,
        .num_joints = t->num_joints,
        .position = (double *)t->position,
        .velocity = (double *)t->velocity,
        .acceleration = (double *)t->acceleration,
    };
    return rig_joint_target_t_encode(buf, 0, maxlen, &m);
}

static int decode_joint_target(msg_joint_target_t *t, const void *buf, int len)
{
    int pos = 0;
    TAKE(check_hash(buf, len, __rig_joint_target_t_get_hash()));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &t->utime, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &t->seq, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &t->next_utime, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &t->num_joints, 1));
    if (!fits(t->num_joints, MSG_MAX_JOINTS)) return -1;
    TAKE(__double_decode_array(buf, pos, len - pos, t->position, t->num_joints));
    TAKE(__double_decode_array(buf, pos, len - pos, t->velocity, t->num_joints));
    TAKE(__double_decode_array(buf, pos, len - pos, t->acceleration, t->num_joints));
    return pos == len ? 0 : -1;
}


static int decode_operator(msg_operator_t *o, const void *buf, int len)
{
    int pos = 0;
    TAKE(check_hash(buf, len, __rig_operator_t_get_hash()));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &o->utime, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &o->seq, 1));
    TAKE(__int8_t_decode_array(buf, pos, len - pos, &o->action, 1));
    TAKE(decode_string(buf, pos, len - pos, o->law, MSG_LAW_LEN));
    return pos == len ? 0 : -1;
}

static int decode_force(msg_force_t *f, const void *buf, int len)
{
    int pos = 0;
    TAKE(check_hash(buf, len, __rig_force_t_get_hash()));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &f->utime, 1));
    TAKE(__int64_t_decode_array(buf, pos, len - pos, &f->seq, 1));
    TAKE(__int32_t_decode_array(buf, pos, len - pos, &f->num_values, 1));
    if (!fits(f->num_values, MSG_MAX_FORCES)) return -1;
    for (int i = 0; i < f->num_values; i++) TAKE(decode_string(buf, pos, len - pos, f->name[i], MSG_FORCE_NAME_LEN));
    TAKE(__double_decode_array(buf, pos, len - pos, f->value, f->num_values));
    return pos == len ? 0 : -1;
}

/* Each decoder fills a copy and hands it over whole: a message refused half-way leaves nothing
 * of itself in the caller's state. */
#define DECODE_WHOLE(type, decode) \
    type copy = { 0 }; \
    if (decode(&copy, buf, len)) return -1; \
    memcpy(out, &copy, sizeof copy); \
    return 0

int msg_state_decode(msg_state_t *out, const void *buf, int len) { DECODE_WHOLE(msg_state_t, decode_state); }
int msg_command_decode(msg_command_t *out, const void *buf, int len) { DECODE_WHOLE(msg_command_t, decode_command); }
int msg_joint_target_decode(msg_joint_target_t *out, const void *buf, int len)
{
    DECODE_WHOLE(msg_joint_target_t, decode_joint_target);
}
int msg_operator_decode(msg_operator_t *out, const void *buf, int len)
{
    DECODE_WHOLE(msg_operator_t, decode_operator);
}
int msg_force_decode(msg_force_t *out, const void *buf, int len) { DECODE_WHOLE(msg_force_t, decode_force); }
