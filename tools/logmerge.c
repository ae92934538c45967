/* logmerge.c - rig-logmerge: the log a replay plays, with the states the run's controller took.
 *
 *   rig-logmerge LOG OUT [--states STATES] [--answered-only] [--prefix P]
 *
 * LOG is lcm-logger's log.lcm (every channel, but it may have dropped messages). OUT is LOG and:
 *  --states: STATES is the plant's own states.lcm of a lockstep run (every state it published,
 *    nothing else; its timestamps are sim time, not the logger's wall clock, so the two cannot
 *    simply be sorted together). Each state LOG misses is put back where the run had it: just
 *    before the first LOG event that must have come after it, i.e. a later state or the command
 *    answering it (the plant publishes state k+1 only after command k). It takes that event's
 *    timestamp, so OUT stays in time order for lcm-logplayer. A state found in both files must
 *    be the same bytes: otherwise the files are from different runs.
 *  --answered-only: leaves out the states the run's controller did not take (real time: it was
 *    late, and its one-deep state queue kept one of several). Its commands say which: command
 *    seq counts the states it answered, so two recorded commands with consecutive seq but state
 *    seqs k and k + n mean it skipped the n - 1 states between (a gap in both is the logger's).
 *    A skip the logger's losses make ambiguous is kept and counted.
 * OUT is written as OUT.tmp and renamed when complete.
 *
 * Exit status: 0 ok, 1 a file or data error (the message names the file and the event), 2 usage. */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "log_tool.h"

#define PROGRAM "rig-logmerge"

typedef struct { /* one state of STATES */
    int64_t seq;
    int32_t len;
    uint8_t *data;
    bool in_log; /* LOG has it too */
} recorded_state_t;

typedef struct { /* states the controller skipped: first < seq < last */
    int64_t first, last;
} skip_t;

typedef struct {
    recorded_state_t *states;
    size_t count, next; /* states[next...] not yet written to OUT */
    skip_t *skips;
    size_t num_skips, skip_next;
    const char *channel, *command_channel;
    lcm_eventlog_t *out;
    int64_t written, inserted, skipped, ambiguous;
} merge_t;

static int usage(FILE *f, int rc)
{
    fprintf(f, "usage: %s LOG OUT [--states STATES] [--answered-only] [--prefix P]\n", PROGRAM);
    if (rc == 0)
        fprintf(f, "Writes OUT: the lcm-logger LOG of a run, for a replay.\n"
                   "  --states STATES  put back every state LOG missed from STATES (the plant's --record\n"
                   "                   file of a lockstep run), each just before the first event after it\n"
                   "  --answered-only  leave out the states the run's controller skipped (real time)\n"
                   "  --prefix P       channel prefix of the rig (channel_prefix in its config)\n"
                   "Exit status: 0 ok, 1 a file or data error, 2 bad usage.\n");
    return rc;
}

static recorded_state_t *find(const merge_t *m, int64_t seq)
{
    size_t lo = 0, hi = m->count;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (m->states[mid].seq < seq) lo = mid + 1;
        else hi = mid;
    }
    return lo < m->count && m->states[lo].seq == seq ? &m->states[lo] : NULL;
}

static int write_event(merge_t *m, int64_t timestamp, const char *channel, const void *data, int32_t len)
{
    lcm_eventlog_event_t ev = { .timestamp = timestamp,
                                .channellen = (int32_t)strlen(channel),
                                .datalen = len,
                                .channel = (char *)channel,
                                .data = (void *)data };
    m->written++;
    return lcm_eventlog_write_event(m->out, &ev);
}

/* Writes the recorded states with seq < BEFORE that LOG does not have, stamped TIMESTAMP. */
static int insert_before(merge_t *m, int64_t before, int64_t timestamp)
{
    for (; m->next < m->count && m->states[m->next].seq < before; m->next++) {
        recorded_state_t *s = &m->states[m->next];
        if (s->in_log) continue;
        if (write_event(m, timestamp, m->channel, s->data, s->len)) return -1;
        m->inserted++;
    }
    return 0;
}

/* STATES into memory, in seq order; -1 after a message. */
static int read_states(merge_t *m, const char *path)
{
    logread_t *log = log_tool_open(PROGRAM, path);
    if (!log) return -1;
    size_t capacity = 0;
    int rc = 0;
    logread_event_t ev;
    char why[ERR_LEN];
    msg_state_t s;
    while (rc == 0 && logread_next(log, &ev) == 1) {
        if (strcmp(ev.channel, m->channel)) {
            fprintf(stderr, "%s: %s: event %lld is on %s: not a states record (only %s)\n", PROGRAM, path,
                    (long long)ev.eventnum, ev.channel, m->channel);
            rc = -1;
        } else if (msg_state_decode_why(&s, ev.data, ev.datalen, why)) {
            rc = log_tool_undecoded(PROGRAM, path, &ev, "rig_state_t", why);
        } else if (m->count && s.seq <= m->states[m->count - 1].seq) {
            fprintf(stderr, "%s: %s: event %lld: state seq %lld after %lld (a record is in seq order)\n", PROGRAM, path,
                    (long long)ev.eventnum, (long long)s.seq, (long long)m->states[m->count - 1].seq);
            rc = -1;
        } else {
            rc = log_tool_grow(PROGRAM, (void **)&m->states, &capacity, m->count + 1, sizeof *m->states, 4096);
            uint8_t *copy = rc ? NULL : malloc((size_t)ev.recorded_len);
            if (!rc && !copy) {
                fprintf(stderr, "%s: out of memory\n", PROGRAM);
                rc = -1;
            }
            if (!rc) {
                memcpy(copy, ev.data, (size_t)ev.recorded_len);
                m->states[m->count++] = (recorded_state_t){ s.seq, ev.recorded_len, copy, false };
            }
        }
    }
    log_tool_say_damage(PROGRAM, log);
    logread_close(log);
    if (rc == 0 && m->count == 0) {
        fprintf(stderr, "%s: %s: no states in it (not an LCM log, or empty)\n", PROGRAM, path);
        rc = -1;
    }
    return rc;
}

/* The states the controller skipped, from the recorded commands' seq and state_seq. */
static int find_skips(merge_t *m, const char *path)
{
    logread_t *log = log_tool_open(PROGRAM, path);
    if (!log) return -1;
    size_t capacity = 0;
    int64_t last_seq = -1, last_state = -1;
    int rc = 0;
    logread_event_t ev;
    char why[ERR_LEN];
    while (rc == 0 && logread_next(log, &ev) == 1) {
        msg_command_t c;
        if (strcmp(ev.channel, m->command_channel)) {
        } else if (msg_command_decode_why(&c, ev.data, ev.datalen, why)) {
            rc = log_tool_undecoded(PROGRAM, path, &ev, "rig_command_t", why);
        } else if (c.state_seq > last_state) { /* the first answer to each state */
            int64_t answered = c.seq - last_seq, passed = c.state_seq - last_state;
            if (last_seq >= 0 && answered == 1 && passed > 1) {
                rc = log_tool_grow(PROGRAM, (void **)&m->skips, &capacity, m->num_skips + 1, sizeof *m->skips, 256);
                if (rc == 0) m->skips[m->num_skips++] = (skip_t){ last_state, c.state_seq };
            } else if (last_seq >= 0 && answered > 1 && answered < passed) {
                m->ambiguous += passed - answered; /* some skipped, some lost: which is unknown */
            }
            last_seq = c.seq;
            last_state = c.state_seq;
        }
    }
    logread_close(log);
    return rc;
}

static bool skipped(merge_t *m, int64_t seq)
{
    while (m->skip_next < m->num_skips && m->skips[m->skip_next].last <= seq) m->skip_next++;
    return m->skip_next < m->num_skips && m->skips[m->skip_next].first < seq;
}

/* LOG into OUT with the missing states put back; -1 after a message. */
static int merge(merge_t *m, const char *path)
{
    logread_t *log = log_tool_open(PROGRAM, path);
    if (!log) return -1;
    int rc = 0;
    int64_t events = 0, last_timestamp = 0;
    logread_event_t ev;
    char why[ERR_LEN];
    while (rc == 0 && logread_next(log, &ev) == 1) {
        events++;
        last_timestamp = ev.timestamp;
        if (!strcmp(ev.channel, m->channel)) {
            msg_state_t s;
            recorded_state_t *r = NULL;
            if (msg_state_decode_why(&s, ev.data, ev.datalen, why)) {
                rc = log_tool_undecoded(PROGRAM, path, &ev, "rig_state_t", why);
            } else if (skipped(m, s.seq)) {
                m->skipped++;
                continue;
            } else if (!m->count) { /* no states record: LOG's states as they are */
            } else if (!(r = find(m, s.seq)) || r->len != ev.datalen || memcmp(r->data, ev.data, (size_t)r->len)) {
                fprintf(stderr, "%s: %s: event %lld: state seq %lld %s the states record: not the same run\n", PROGRAM,
                        path, (long long)ev.eventnum, (long long)s.seq, r ? "differs from" : "is not in");
                rc = -1;
            } else {
                r->in_log = true; /* a lockstep resend repeats it: both copies stay */
                rc = insert_before(m, s.seq, ev.timestamp);
                if (m->next < m->count && m->states[m->next].seq == s.seq) m->next++;
            }
        } else if (!strcmp(ev.channel, m->command_channel) && m->count) {
            msg_command_t c;
            if (msg_command_decode_why(&c, ev.data, ev.datalen, why)) {
                rc = log_tool_undecoded(PROGRAM, path, &ev, "rig_command_t", why);
            } else {
                rc = insert_before(m, c.state_seq + 1, ev.timestamp);
            }
        }
        if (rc == 0 && write_event(m, ev.timestamp, ev.channel, ev.data, ev.recorded_len)) rc = -2;
    }
    log_tool_say_damage(PROGRAM, log);
    bool damaged = logread_damaged(log);
    logread_close(log);
    if (rc == 0 && events == 0) { /* a damaged first event has been said */
        if (!damaged) fprintf(stderr, "%s: %s: no LCM events (not an LCM log?)\n", PROGRAM, path);
        rc = -1;
    }
    if (rc == 0 && insert_before(m, INT64_MAX, last_timestamp)) rc = -2; /* the run's last states */
    return rc;
}

int main(int argc, char **argv)
{
    const char *paths[2], *prefix = "", *states_path = NULL;
    bool answered_only = false;
    int num_paths = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return usage(stdout, 0);
        if (!strcmp(argv[i], "--prefix") && i + 1 < argc) prefix = argv[++i];
        else if (!strcmp(argv[i], "--states") && i + 1 < argc) states_path = argv[++i];
        else if (!strcmp(argv[i], "--answered-only")) answered_only = true;
        else if (argv[i][0] == '-' || num_paths == 2) return usage(stderr, 2);
        else paths[num_paths++] = argv[i];
    }
    if (num_paths != 2) return usage(stderr, 2);
    const char *log_path = paths[0], *out_path = paths[1];

    char state_channel[BUS_CHANNEL_LEN], command_channel[BUS_CHANNEL_LEN], tmp[4096];
    bus_channel(state_channel, prefix, "RIG_STATE");
    bus_channel(command_channel, prefix, "RIG_COMMAND");
    merge_t m = { .channel = state_channel, .command_channel = command_channel };
    if (states_path && read_states(&m, states_path)) return 1;
    if (answered_only && find_skips(&m, log_path)) return 1;

    snprintf(tmp, sizeof tmp, "%s.tmp", out_path);
    if (!(m.out = lcm_eventlog_create(tmp, "w"))) {
        fprintf(stderr, "%s: %s: cannot create: %s\n", PROGRAM, tmp, strerror(errno));
        return 1;
    }
    int rc = merge(&m, log_path);
    if (rc == -2) fprintf(stderr, "%s: %s: write failed: %s\n", PROGRAM, tmp, strerror(errno));
    lcm_eventlog_destroy(m.out);
    if (rc == 0 && rename(tmp, out_path)) {
        fprintf(stderr, "%s: %s: cannot rename to %s: %s\n", PROGRAM, tmp, out_path, strerror(errno));
        rc = -1;
    }
    if (rc) remove(tmp);
    else {
        fprintf(stderr, "%s: %s: %lld events", PROGRAM, out_path, (long long)m.written);
        if (states_path)
            fprintf(stderr, ", %lld of %zu states put back from %s", (long long)m.inserted, m.count, states_path);
        if (answered_only)
            fprintf(stderr,
                    ", %lld states the controller skipped left out (%lld more unknown: the logger lost commands there)",
                    (long long)m.skipped, (long long)m.ambiguous);
        fputc('\n', stderr);
    }
    for (size_t i = 0; i < m.count; i++) free(m.states[i].data);
    free(m.states);
    free(m.skips);
    return rc ? 1 : 0;
}
