/* logmerge.c - rig-logmerge: the log a replay plays, with the states the run's controller took.
 *
 *   rig-logmerge LOG OUT [--states STATES] [--answered-only] [--prefix P]
 *   rig-logmerge --records OUT [--log LOG] [--json FILE] [--prefix P] [--keep-damaged] RECORD...
 *
 * --records (issue 13): OUT is one log of a run (real time or lockstep) from the processes' own
 * records (--record, lib/core/record.h; a lockstep plant's is states.lcm) and what LOG
 * (lcm-logger's) holds that no record does, in time order, each publication once (told by its
 * seal, which a record and the logger share); the JSON gives per channel events, first and last
 * seq, seq gaps and sources, and where each file ends.
 *   Time: every event is placed and stamped in OUT by its seal's sent_us, the wall clock when it
 * was published (an event without a seal, such as LCM_SELF_TEST, keeps its file's timestamp; an
 * event is never put before its file's previous one): the order it was sent in, which is the
 * order the processes on the bus took it in (one socket each), whatever a starved logger's
 * receive times say. An event LOG holds in seal order is taken from LOG, a record's copy left
 * out; one LOG heard after an event sealed later (its socket took it late) and what LOG missed
 * come from the records at their seal's time (logged_in_order).
 * A record's own timestamp is not the wall clock in every case: a
 * lockstep plant stamps states.lcm in sim time (from 0), and a real-time plant stamps each state
 * with its tick's utime, the tick's scheduled time, where its seal says when it went out (a few us
 * later; more on a tick the plant woke late for). So each state comes before the command that
 * answers it, on one clock. The controller and teleop
 * stamp their records with the time they seal, so their events keep their timestamps.
 *   Bad input, each said in one line naming the file: a damaged or empty file (--keep-damaged
 * takes a damaged one up to the damage: a record on a full disk); a record with a channel other
 * than PREFIX RIG_* (another rig's); with --log, a record none of whose sealed events LOG holds
 * (another run's: the seal's sender id is drawn at each start); a sealed event in two records
 * (one record given under two names). The another-run rule is safe for a record of
 * the run itself: launch.sh starts the logger before every other process and stops it after
 * them once its file has stopped growing, every process publishes again and again (the plant at
 * 1 kHz, the controller a command per state and its status, teleop its stream), and a logger that
 * drops drops bursts, not all of one process's messages; a record cut short on a full disk holds
 * its first events, which the logger heard. Only events sent while LOG was recording are judged:
 * when LOG ends in damage (taken with --keep-damaged), a record sent wholly after it passes.
 * OUT and the JSON are whole, or not there.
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
#include <sys/stat.h>

#include <lcm/lcm.h>

#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "core/outfile.h"
#include "core/record.h"
#include "core/seal.h"
#include "log_tool.h"

#define PROGRAM "rig-logmerge"

typedef struct { /* one state of STATES */
    int64_t seq;
    int32_t len;          /* its encoding (compared: a resend's seal differs, its encoding not) */
    int32_t recorded_len; /* with its seal, as recorded (written) */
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
    fprintf(f, "       %s --records OUT [--log LOG] [--json FILE] [--prefix P] [--keep-damaged] RECORD...\n", PROGRAM);
    if (rc == 0)
        fprintf(f, "Writes OUT: the lcm-logger LOG of a run, for a replay.\n"
                   "  --states STATES  put back every state LOG missed from STATES (the plant's --record\n"
                   "                   file of a lockstep run), each just before the first event after it\n"
                   "  --answered-only  leave out the states the run's controller skipped (real time)\n"
                   "  --prefix P       channel prefix of the rig (channel_prefix in its config)\n"
                   "--records: OUT is the RECORDs (the processes' own, --record) and what LOG (the bus\n"
                   "logger's) holds that no RECORD does, in time order, each event once (the seal tells a\n"
                   "publication); events are placed and stamped by their seal's send time (wall clock;\n"
                   "without a seal, the file's timestamp); --json FILE: per channel events, first and last\n"
                   "seq, seq gaps, sources, and where each file ends. A damaged file is an error;\n"
                   "--keep-damaged takes it up to the damage (a record on a full disk), said and in the\n"
                   "JSON. With --log, a RECORD none of whose sealed events LOG holds is another run's.\n"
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
        if (write_event(m, timestamp, m->channel, s->data, s->recorded_len)) return -1;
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
                m->states[m->count++] = (recorded_state_t){ s.seq, ev.datalen, ev.recorded_len, copy, false };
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


/* ---- --records: one log of a run from the processes' own records and the logger's log ---- */

#define MAX_SOURCES 32
#define MAX_CHANNELS 64

typedef struct {
    const char *path;
    bool is_log; /* the bus logger's: what it holds is taken from it, in its order */
    logread_t *r;
    logread_event_t ev;
    bool has;
    int64_t at; /* the event's time in OUT (event_time) */
    int64_t used;
    int64_t sealed, judged, heard; /* a record's: sealed events, of them sent while LOG was there, and in LOG */
    int64_t first_at, last_at;     /* the span of its events' times in OUT */
    int64_t in_order_high;         /* LOG's: the latest seal of its events in seal order (logged_in_order) */
    bool spanned;
    char damage[ERR_LEN];
} source_t;

typedef struct {
    char name[BUS_CHANNEL_LEN];
    int64_t events, first_seq, last_seq, gaps, missing;
    uint32_t sources; /* bit i: source i gave events */
} channel_count_t;

typedef struct {
    uint64_t *slots; /* hashes of events, 0 empty */
    uint8_t *owner;  /* the record each came from (its index); NULL when not kept */
    size_t mask;
} seen_t;

/* Room for EVENTS at most half full; OWNERS: keep each one's record. -1 after a message. */
static int seen_alloc(seen_t *s, size_t events, bool owners)
{
    size_t size = 1024;
    while (size < 2 * events + 2) size *= 2;
    s->mask = size - 1;
    if ((s->slots = calloc(size, sizeof *s->slots)) && (!owners || (s->owner = malloc(size)))) return 0;
    fprintf(stderr, "%s: out of memory\n", PROGRAM);
    return -1;
}

static uint64_t event_hash(const logread_event_t *ev)
{
    /* the seal (its sender and counter) makes each publication unique; without one, all of it */
    const uint8_t *d = ev->data;
    int32_t n = ev->recorded_len, from = n > ev->datalen ? ev->datalen : 0;
    uint64_t h = 0xcbf29ce484222325ull;
    for (const char *c = ev->channel; *c; c++) h = (h ^ (uint8_t)*c) * 0x100000001b3ull;
    for (int32_t i = from; i < n; i++) h = (h ^ d[i]) * 0x100000001b3ull;
    return h | 1;
}

/* The slot holding H, or the empty one where it would go. */
static size_t seen_slot(const seen_t *s, uint64_t h)
{
    size_t i = h & s->mask;
    while (s->slots[i] && s->slots[i] != h) i = (i + 1) & s->mask;
    return i;
}

/* The event's time in OUT: its seal's sent_us, the wall clock when it was published, where it has
 * one (a lockstep plant stamps its record, states.lcm, in sim time; a logger starved on a loaded
 * host receives late: every process on the bus reads one socket, so the order in which they were
 * sent is the order a controller took them in), else (LCM_SELF_TEST, a tool's unsealed message)
 * its timestamp. Never before the same file's event before it (two senders seal, then send: a
 * few us apart, the logger's order stands). */
static int64_t event_time(const source_t *src)
{
    int64_t sent = seal_sent_us(src->ev.data, src->ev.recorded_len);
    int64_t at = sent >= 0 ? sent : src->ev.timestamp;
    return src->spanned && at < src->last_at ? src->last_at : at;
}

/* Whether LOG heard an event sealed at SENT in the order it was sealed: not after one sealed later.
 * A logger's socket may take a datagram late (a state 2.4 ms after the command answering it, in a
 * loaded CI run): LOG's order is then not the one the processes took it in, and where a record
 * holds the event its copy, at its seal's time, is the event's place. Seal order is causal on one
 * host: a reply is sealed after what it answers was received, so after it was sealed (a sender
 * preempted between sealing and sending sends later than its seal, never earlier). HIGH: the
 * latest seal so far of the events in order. */
static bool logged_in_order(int64_t *high, int64_t sent)
{
    if (sent >= *high) {
        if (sent > *high) *high = sent;
        return true;
    }
    return false;
}

static bool overlap(const source_t *a, const source_t *b)
{
    return a->spanned && b->spanned && a->first_at <= b->last_at && b->first_at <= a->last_at;
}

/* Record I, none of whose events LOG (the last source) holds: still of this run when it was sent
 * while LOG or a record LOG heard from was being sent (a logger that missed it all: starved on a
 * loaded host, its file stopped growing and launch.sh stopped it). When LOG heard none of any
 * record: while another record was, and after LOG began (the logger starts first): a record of
 * an earlier run was sent before. */
static bool of_this_run(const source_t *src, int n, int i)
{
    const source_t *log = &src[n - 1];
    bool any_heard = false;
    for (int j = 0; j < n - 1; j++) any_heard |= src[j].heard > 0;
    for (int j = 0; j < n; j++)
        if (j != i && (src[j].is_log || src[j].heard || !any_heard) && overlap(&src[i], &src[j]))
            return any_heard || (log->spanned && log->first_at <= src[i].first_at);
    return false;
}

/* Opens SRC and reads its first event; -1 after a message. */
static int source_next(source_t *src, bool keep_damaged)
{
    src->has = logread_next(src->r, &src->ev) == 1;
    if (src->has) src->at = event_time(src);
    if (!src->has && logread_damaged(src->r)) {
        logread_damage(src->r, src->damage);
        if (!keep_damaged || logread_events(src->r) == 0) {
            fprintf(stderr, "%s: %s\n", PROGRAM, src->damage);
            return -1;
        }
        fprintf(stderr, "%s: %s (kept up to there)\n", PROGRAM, src->damage);
    }
    return 0;
}

static int check_record_event(const source_t *src, const char *prefix)
{
    size_t n = strlen(prefix);
    if (src->is_log || (!strncmp(src->ev.channel, prefix, n) && !strncmp(src->ev.channel + n, "RIG_", 4))) return 0;
    fprintf(stderr, "%s: %s: event %lld on %s: not a record of this rig (its channels are %sRIG_*)\n", PROGRAM,
            src->path, (long long)src->ev.eventnum, src->ev.channel, prefix);
    return -1;
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') fputc('\\', f);
        if ((unsigned char)*s >= 0x20) fputc(*s, f);
    }
    fputc('"', f);
}

static int write_record_json(const char *path, source_t *src, int num_sources, channel_count_t *ch, int num_channels)
{
    char err[ERR_LEN];
    FILE *f = outfile_open(path, err);
    if (!f) {
        fprintf(stderr, "%s: %s\n", PROGRAM, err);
        return -1;
    }
    fprintf(f, "{\"channels\":{");
    for (int c = 0; c < num_channels; c++) {
        fprintf(f, "%s", c ? "," : "");
        json_string(f, ch[c].name);
        fprintf(f,
                ":{\"events\":%lld,\"first_seq\":%lld,\"last_seq\":%lld,\"seq_gaps\":%lld,\"seq_missing\":%lld,"
                "\"sources\":[",
                (long long)ch[c].events, (long long)ch[c].first_seq, (long long)ch[c].last_seq, (long long)ch[c].gaps,
                (long long)ch[c].missing);
        for (int i = 0, k = 0; i < num_sources; i++)
            if (ch[c].sources & (1u << i)) {
                fprintf(f, "%s", k++ ? "," : "");
                json_string(f, src[i].path);
            }
        fprintf(f, "]}");
    }
    fprintf(f, "},\"files\":[");
    for (int i = 0; i < num_sources; i++) {
        fprintf(f, "%s{\"path\":", i ? "," : "");
        json_string(f, src[i].path);
        fprintf(f, ",\"kind\":\"%s\",\"events\":%lld,\"merged\":%lld,\"ends\":", src[i].is_log ? "bus log" : "record",
                (long long)logread_events(src[i].r), (long long)src[i].used);
        json_string(f, src[i].damage[0] ? src[i].damage : "whole");
        fputc('}', f);
    }
    fprintf(f, "]}\n");
    if (outfile_close(f, path, err)) {
        fprintf(stderr, "%s: %s\n", PROGRAM, err);
        return -1;
    }
    return 0;
}

static channel_count_t *channel_of(channel_count_t *ch, int *num, const char *name)
{
    for (int c = 0; c < *num; c++)
        if (!strcmp(ch[c].name, name)) return &ch[c];
    if (*num == MAX_CHANNELS) return NULL;
    channel_count_t *c = &ch[(*num)++];
    snprintf(c->name, sizeof c->name, "%s", name);
    c->first_seq = c->last_seq = -1;
    return c;
}

/* The sources' events in time order into OUT (each once), and JSON_PATH; -1 after a message and
 * nothing left behind. */
static int merge_records(source_t *src, int n, const char *out_path, const char *json_path, const char *prefix,
                         bool keep_damaged)
{
    static channel_count_t ch[MAX_CHANNELS];
    int num_channels = 0, rc = 0;
    seen_t seen = { 0 }, heard = { 0 }; /* the records' events; LOG's sealed ones */
    int64_t record_events = 0;
    /* pass 1: the records checked and counted; 2: their events, for a record given twice; 3: the
     * bus log's sealed events, which the merge takes from it; 4: the merge */
    for (int i = 0; i < n && rc == 0; i++) {
        if (!(src[i].r = log_tool_open(PROGRAM, src[i].path))) return -1;
        if (src[i].is_log) continue;
        while (rc == 0 && (rc = source_next(&src[i], keep_damaged)) == 0 && src[i].has)
            rc = check_record_event(&src[i], prefix), record_events++;
        logread_close(src[i].r);
        src[i].r = NULL;
    }
    if (rc == 0) rc = seen_alloc(&seen, (size_t)record_events, true);
    for (int i = 0; i < n && rc == 0; i++) { /* pass 2 */
        if (src[i].is_log) continue;
        if (!(src[i].r = log_tool_open(PROGRAM, src[i].path))) rc = -1;
        logread_event_t ev;
        while (rc == 0 && logread_next(src[i].r, &ev) == 1) {
            uint64_t h = event_hash(&ev);
            size_t slot = seen_slot(&seen, h);
            if (seen.slots[slot] && seen.owner[slot] != i && ev.recorded_len > ev.datalen) {
                /* one publication (its seal) in two records: one record under two names */
                fprintf(stderr, "%s: %s: event %lld is also in %s: the same record given twice\n", PROGRAM, src[i].path,
                        (long long)ev.eventnum, src[seen.owner[slot]].path);
                rc = -1;
            }
            seen.slots[slot] = h;
            seen.owner[slot] = (uint8_t)i;
        }
        if (src[i].r) logread_close(src[i].r);
        src[i].r = NULL;
    }
    /* pass 3: where LOG holds an event in seal order, the merge takes LOG's copy and leaves a
     * record's out; one LOG took late (after an event sealed later) is taken from its record when
     * one holds it (logged_in_order). A sealed event takes at least its header, a channel byte and
     * the seal: the file's size bounds their number. */
    const source_t *log = src[n - 1].is_log ? &src[n - 1] : NULL;
    struct stat log_stat;
    if (log && rc == 0) {
        logread_t *r = log_tool_open(PROGRAM, log->path);
        if (!r) {
            rc = -1;
        } else if (stat(log->path, &log_stat)) {
            fprintf(stderr, "%s: %s: %s\n", PROGRAM, log->path, strerror(errno));
            rc = -1;
        } else {
            rc = seen_alloc(&heard, (size_t)log_stat.st_size / (28 + 1 + SEAL_BYTES), false);
        }
        logread_event_t ev;
        int64_t high = INT64_MIN / 2;
        while (rc == 0 && logread_next(r, &ev) == 1)
            if (ev.recorded_len > ev.datalen) {
                uint64_t h = event_hash(&ev);
                bool in_order = logged_in_order(&high, seal_sent_us(ev.data, ev.recorded_len));
                if (in_order || !seen.slots[seen_slot(&seen, h)]) heard.slots[seen_slot(&heard, h)] = h;
            }
        if (r) logread_close(r);
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", out_path);
    lcm_eventlog_t *out = NULL;
    if (rc == 0 && !(out = lcm_eventlog_create(tmp, "w"))) {
        fprintf(stderr, "%s: %s: cannot create: %s\n", PROGRAM, tmp, strerror(errno));
        rc = -1;
    }
    for (int i = 0; i < n && rc == 0; i++) {
        src[i].damage[0] = '\0';
        if (!src[i].r && !(src[i].r = log_tool_open(PROGRAM, src[i].path))) rc = -1;
        else rc = source_next(&src[i], keep_damaged);
        if (rc == 0 && !src[i].has && !src[i].damage[0] && logread_events(src[i].r) == 0) {
            fprintf(stderr, "%s: %s: no LCM events (empty)\n", PROGRAM, src[i].path);
            rc = -1;
        }
    }
    int64_t written = 0;
    while (rc == 0) {
        int best = -1;
        for (int i = 0; i < n; i++)
            if (src[i].has && (best < 0 || src[i].at < src[best].at)) best = i;
        if (best < 0) break;
        source_t *s = &src[best];
        if (!s->spanned) s->first_at = s->at, s->spanned = true;
        s->last_at = s->at;
        bool dup = false; /* a record's event LOG holds too: taken from LOG, where LOG has it in order */
        if (s->is_log && s->ev.recorded_len > s->ev.datalen) {
            uint64_t h = event_hash(&s->ev);
            dup = !logged_in_order(&s->in_order_high, seal_sent_us(s->ev.data, s->ev.recorded_len)) &&
                  seen.slots[seen_slot(&seen, h)]; /* out of order: the record's copy, at its seal's time */
        }
        if (!s->is_log && s->ev.recorded_len > s->ev.datalen) {
            s->sealed++;
            s->judged += log && (log->has || !log->damage[0]); /* LOG was there when it was sent */
            if (heard.slots && (dup = heard.slots[seen_slot(&heard, event_hash(&s->ev))] != 0)) s->heard++;
        }
        if (!dup) {
            lcm_eventlog_event_t ev = { .eventnum = written,
                                        .timestamp = s->at,
                                        .channellen = (int32_t)strlen(s->ev.channel),
                                        .datalen = s->ev.recorded_len,
                                        .channel = (char *)s->ev.channel,
                                        .data = (void *)s->ev.data };
            if (lcm_eventlog_write_event(out, &ev)) {
                fprintf(stderr, "%s: %s: write failed: %s\n", PROGRAM, tmp, strerror(errno));
                rc = -1;
                break;
            }
            written++;
            s->used++;
            channel_count_t *c = channel_of(ch, &num_channels, s->ev.channel);
            if (c) {
                int64_t seq = record_seq_of(s->ev.data, s->ev.recorded_len);
                if (c->events && seq > c->last_seq + 1) c->gaps++, c->missing += seq - c->last_seq - 1;
                if (!c->events) c->first_seq = seq;
                if (seq > c->last_seq) c->last_seq = seq;
                c->events++;
                c->sources |= 1u << best;
            }
        }
        rc = source_next(s, keep_damaged);
    }
    if (out && (fflush(out->f) || ferror(out->f)) && rc == 0) {
        fprintf(stderr, "%s: %s: write failed: %s\n", PROGRAM, tmp, strerror(errno));
        rc = -1;
    }
    if (out) lcm_eventlog_destroy(out);
    if (rc == 0 && written == 0) {
        fprintf(stderr, "%s: %s: no events in any file\n", PROGRAM, out_path);
        rc = -1;
    }
    for (int i = 0; i < n && rc == 0; i++)
        if (src[i].judged && !src[i].heard) {
            if (!of_this_run(src, n, i)) {
                fprintf(stderr, "%s: %s: none of its %lld sealed events is in %s: a record of another run\n", PROGRAM,
                        src[i].path, (long long)src[i].judged, log->path);
                rc = -1;
            } else {
                fprintf(stderr,
                        "%s: %s: %s holds none of its %lld sealed events (the logger missed them: starved, or not on "
                        "their lane, bus.lanes); "
                        "taken, as it was sent while the run's other files were\n",
                        PROGRAM, src[i].path, log->path, (long long)src[i].judged);
            }
        }
    if (rc == 0 && json_path) rc = write_record_json(json_path, src, n, ch, num_channels);
    if (rc == 0 && rename(tmp, out_path)) {
        fprintf(stderr, "%s: %s: cannot rename to %s: %s\n", PROGRAM, tmp, out_path, strerror(errno));
        rc = -1;
    }
    if (rc) {
        remove(tmp);
        if (json_path) remove(json_path);
    } else {
        fprintf(stderr, "%s: %s: %lld events from %d files\n", PROGRAM, out_path, (long long)written, n);
    }
    for (int i = 0; i < n; i++)
        if (src[i].r) logread_close(src[i].r);
    free(seen.slots);
    free(seen.owner);
    free(heard.slots);
    return rc;
}

/* rig-logmerge --records OUT [--log LOG] [--json FILE] [--prefix P] [--keep-damaged] RECORD... */
static int main_records(int argc, char **argv)
{
    static source_t src[MAX_SOURCES];
    int n = 0;
    const char *out = NULL, *json = NULL, *prefix = "", *log = NULL;
    bool keep_damaged = false;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--records")) continue;
        if (!strcmp(argv[i], "--log") && i + 1 < argc) log = argv[++i];
        else if (!strcmp(argv[i], "--json") && i + 1 < argc) json = argv[++i];
        else if (!strcmp(argv[i], "--prefix") && i + 1 < argc) prefix = argv[++i];
        else if (!strcmp(argv[i], "--keep-damaged")) keep_damaged = true;
        else if (argv[i][0] == '-') return usage(stderr, 2);
        else if (!out) out = argv[i];
        else if (n == MAX_SOURCES - 1) {
            fprintf(stderr, "%s: more than %d records\n", PROGRAM, MAX_SOURCES - 1);
            return 2;
        } else src[n++] = (source_t){ .path = argv[i] };
    }
    if (!out || n == 0) return usage(stderr, 2);
    if (log) src[n++] = (source_t){ .path = log, .is_log = true, .in_order_high = INT64_MIN / 2 };
    for (int i = 0; i < n; i++)
        for (int j = 0; j < i; j++)
            if (!strcmp(src[i].path, src[j].path)) {
                fprintf(stderr, "%s: %s: given twice\n", PROGRAM, src[i].path);
                return 2;
            }
    return merge_records(src, n, out, json, prefix, keep_damaged) ? 1 : 0;
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--records")) return main_records(argc, argv);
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
