/* logcsv.c - rig-logcsv: one channel of an LCM log as CSV on stdout, for plots and for the
 * shell-based integration tests.
 *
 *   rig-logcsv LOG CHANNEL [--prefix P]
 *
 * CHANNEL is RIG_STATE, RIG_COMMAND, RIG_JOINT_TARGET, RIG_PROBE_TARGET or RIG_STATUS; the log channel read is
 * P + CHANNEL. A header line comes first, then one row per message in log order (a state the
 * plant republished in lockstep shows up once per copy). Doubles are printed with %.17g so they
 * read back bit for bit. Joint columns are named after the joints of the first RIG_STATE in the
 * log ("R1.position"), or j0, j1 ... when the log has none.
 *
 * Exit status: 0 ok, 1 log or data error (the message names the file and the cause), 2 usage. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/bus.h"
#include "core/logread.h"
#include "core/msg.h"
#include "log_tool.h"

#define PROGRAM "rig-logcsv"
#define NAME_LEN 64

static const char *log_path;

/* What every channel's printer shares: the joint column names and the joint count, which must
 * stay the same over the channel or the columns would no longer line up with the header. */
typedef struct {
    char (*names)[NAME_LEN]; /* joint names for headers */
    int32_t num_names;
    int32_t num_joints;     /* of this channel; -1 before its first message */
    int64_t eventnum;       /* of the message being printed, for error messages */
    int32_t num_sensors[3]; /* RIG_STATE strain, force, aux counts, from its first message */
} dump_t;

/* ---- CSV output ------------------------------------------------------------------------------ */

/* RFC 4180 quoting, only where needed: joint names and control-law names are free text. */
static void csv_string(const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, stdout);
        return;
    }
    putchar('"');
    for (; *s; s++) {
        if (*s == '"') putchar('"');
        putchar(*s);
    }
    putchar('"');
}

static void csv_int(int64_t v) { printf(",%" PRId64, v); }
static void csv_dbl(double v) { printf(",%.17g", v); }

/* Per-joint header columns "NAME.FIELD" for each joint, the fields grouped by joint. */
static void header_joints(const dump_t *d, int32_t n, const char *const *fields)
{
    for (int32_t j = 0; j < n; j++)
        for (const char *const *f = fields; *f; f++) {
            char col[NAME_LEN + 32];
            if (j < d->num_names && d->names[j][0]) snprintf(col, sizeof col, "%s.%s", d->names[j], *f);
            else snprintf(col, sizeof col, "j%d.%s", (int)j, *f);
            putchar(',');
            csv_string(col);
        }
}

/* First message: remember the joint count; later ones must match it. */
static int check_joints(dump_t *d, int32_t n, const char *channel)
{
    if (d->num_joints < 0) {
        d->num_joints = n;
        return 0;
    }
    if (n == d->num_joints) return 0;
    fprintf(stderr,
            "%s: %s: event %" PRId64 " on %s has %d joints, earlier ones %d "
            "(one CSV needs a constant joint count)\n",
            PROGRAM, log_path, d->eventnum, channel, (int)n, (int)d->num_joints);
    return -1;
}

static int decode_error(const dump_t *d, const char *channel, const char *type, const char *why)
{
    const logread_event_t ev = { .eventnum = d->eventnum, .channel = channel };
    return log_tool_undecoded(PROGRAM, log_path, &ev, type, why);
}

/* ---- one printer per channel: decode, header before the first row, row ---------------------- */

static int print_state(dump_t *d, const char *channel, const void *data, int len)
{
    static msg_state_t m;
    char why[ERR_LEN];
    if (msg_state_decode_why(&m, data, len, why)) return decode_error(d, channel, "rig_state_t", why);

    bool first = d->num_joints < 0;
    int rc = check_joints(d, m.num_joints, channel);
    if (rc == 0 && first) {
        /* The state names its own joints: the header comes from its first message. */
        d->names = calloc(m.num_joints ? m.num_joints : 1, NAME_LEN);
        if (!d->names) {
            fprintf(stderr, "%s: out of memory\n", PROGRAM);
            rc = -1;
        } else {
            d->num_names = m.num_joints;
            for (int32_t j = 0; j < m.num_joints; j++) snprintf(d->names[j], NAME_LEN, "%s", m.joint_name[j]);
            static const char *const fields[] = { "position", "velocity", "effort", "current", "applied", NULL };
            fputs("utime,seq,backend,command_seq,fault,applied_mode", stdout);
            header_joints(d, m.num_joints, fields);
            /* then the sensors, by index: strain0.., force0.., aux0.. */
            int32_t counts[3] = { m.num_strain, m.num_force, m.num_aux };
            static const char *const kinds[3] = { "strain", "force", "aux" };
            for (int k = 0; k < 3; k++) {
                d->num_sensors[k] = counts[k];
                for (int32_t i = 0; i < counts[k]; i++) printf(",%s%d", kinds[k], (int)i);
            }
            putchar('\n');
        }
    }
    if (rc == 0) {
        printf("%" PRId64, m.utime);
        csv_int(m.seq);
        csv_int(m.backend);
        csv_int(m.command_seq);
        csv_int(m.fault);
        csv_int(m.applied_mode);
        for (int32_t j = 0; j < m.num_joints; j++) {
            csv_dbl(m.position[j]);
            csv_dbl(m.velocity[j]);
            csv_dbl(m.effort[j]);
            csv_dbl(m.current[j]);
            csv_dbl(m.applied[j]);
        }
        if (m.num_strain != d->num_sensors[0] || m.num_force != d->num_sensors[1] || m.num_aux != d->num_sensors[2]) {
            fprintf(stderr, "%s: event %" PRId64 " on %s: sensor counts changed\n", PROGRAM, d->eventnum, channel);
            rc = -1;
        }
        for (int32_t i = 0; rc == 0 && i < m.num_strain; i++) csv_dbl(m.strain[i]);
        for (int32_t i = 0; rc == 0 && i < m.num_force; i++) csv_dbl(m.force[i]);
        for (int32_t i = 0; rc == 0 && i < m.num_aux; i++) csv_dbl(m.aux[i]);
        putchar('\n');
    }
    return rc;
}

static int print_command(dump_t *d, const char *channel, const void *data, int len)
{
    msg_command_t m;
    char why[ERR_LEN];
    if (msg_command_decode_why(&m, data, len, why)) return decode_error(d, channel, "rig_command_t", why);

    bool first = d->num_joints < 0;
    int rc = check_joints(d, m.num_joints, channel);
    if (rc == 0) {
        if (first) {
            static const char *const fields[] = { "value", NULL };
            fputs("utime,seq,state_seq,mode", stdout);
            header_joints(d, m.num_joints, fields);
            putchar('\n');
        }
        printf("%" PRId64, m.utime);
        csv_int(m.seq);
        csv_int(m.state_seq);
        csv_int(m.mode);
        for (int32_t j = 0; j < m.num_joints; j++) csv_dbl(m.value[j]);
        putchar('\n');
    }
    return rc;
}

static int print_joint_target(dump_t *d, const char *channel, const void *data, int len)
{
    msg_joint_target_t m;
    char why[ERR_LEN];
    if (msg_joint_target_decode_why(&m, data, len, why)) return decode_error(d, channel, "rig_joint_target_t", why);

    bool first = d->num_joints < 0;
    int rc = check_joints(d, m.num_joints, channel);
    if (rc == 0) {
        if (first) {
            static const char *const fields[] = { "position", "velocity", NULL };
            fputs("utime,seq", stdout);
            header_joints(d, m.num_joints, fields);
            putchar('\n');
        }
        printf("%" PRId64, m.utime);
        csv_int(m.seq);
        for (int32_t j = 0; j < m.num_joints; j++) {
            csv_dbl(m.position[j]);
            csv_dbl(m.velocity[j]);
        }
        putchar('\n');
    }
    return rc;
}

static int print_status(dump_t *d, const char *channel, const void *data, int len)
{
    msg_status_t m;
    char why[ERR_LEN];
    if (msg_status_decode_why(&m, data, len, why)) return decode_error(d, channel, "rig_status_t", why);

    if (d->num_joints < 0) {
        d->num_joints = 0; /* no joint columns; marks the header as printed */
        fputs("utime,seq,mode,law,fault,last_state_seq,rejected_state,rejected_target,"
              "rejected_operator,probe_accepted,probe_unsigned,probe_forged,probe_replayed,"
              "missed_states,lateness_p50,lateness_p99,lateness_p999,"
              "lateness_max,compute_p50,compute_p99,compute_p999,compute_max,missed_deadlines",
              stdout);
        for (int32_t i = 0; i < m.num_values; i++) printf(",%s", m.value_name[i]); /* the law's own */
        putchar('\n');
        d->num_sensors[0] = m.num_values;
    }
    printf("%" PRId64, m.utime);
    csv_int(m.seq);
    csv_int(m.mode);
    putchar(',');
    csv_string(m.law);
    csv_int(m.fault);
    csv_int(m.last_state_seq);
    csv_int(m.rejected_state);
    csv_int(m.rejected_target);
    csv_int(m.rejected_operator);
    csv_int(m.probe_accepted);
    csv_int(m.probe_unsigned);
    csv_int(m.probe_forged);
    csv_int(m.probe_replayed);
    csv_int(m.missed_states);
    const rig_timing_t *t[2] = { &m.lateness, &m.compute };
    for (int i = 0; i < 2; i++) {
        csv_int(t[i]->p50);
        csv_int(t[i]->p99);
        csv_int(t[i]->p999);
        csv_int(t[i]->max);
    }
    csv_int(m.missed_deadlines);
    for (int32_t i = 0; i < m.num_values && i < d->num_sensors[0]; i++) csv_dbl(m.value[i]);
    putchar('\n');
    return 0;
}

static int print_probe_target(dump_t *d, const char *channel, const void *data, int len)
{
    rig_probe_target_t m;
    char why[ERR_LEN];
    if (msg_probe_target_decode_why(&m, data, len, why)) return decode_error(d, channel, "rig_probe_target_t", why);
    if (d->num_joints < 0) {
        d->num_joints = 0;
        puts("utime,seq,psi,theta,phi,contact_force,engage,signed");
    }
    printf("%" PRId64, m.utime);
    csv_int(m.seq);
    csv_dbl(m.psi);
    csv_dbl(m.theta);
    csv_dbl(m.phi);
    csv_dbl(m.contact_force);
    csv_int(m.engage);
    unsigned char any = 0;
    for (size_t i = 0; i < sizeof m.mac; i++) any |= (unsigned char)m.mac[i];
    csv_int(any != 0);
    putchar('\n');
    return 0;
}

typedef int (*printer_t)(dump_t *d, const char *channel, const void *data, int len);

static const struct {
    const char *name;
    printer_t print;
} kinds[] = {
    { "RIG_STATE", print_state },
    { "RIG_COMMAND", print_command },
    { "RIG_JOINT_TARGET", print_joint_target },
    { "RIG_STATUS", print_status },
    { "RIG_PROBE_TARGET", print_probe_target },
};
#define NUM_KINDS (sizeof kinds / sizeof kinds[0])

/* ---- reading the log ------------------------------------------------------------------------- */


/* Joint names for the headers of channels that do not carry them: from the first RIG_STATE. */
static void prescan_names(dump_t *d, const char *state_channel)
{
    char err[ERR_LEN];
    logread_t *log = logread_open(log_path, err);
    if (!log) return;
    logread_event_t ev;
    while (logread_next(log, &ev) == 1) {
        static msg_state_t m;
        bool found = strcmp(ev.channel, state_channel) == 0 && !msg_state_decode(&m, ev.data, ev.datalen);
        if (!found) continue;
        d->names = calloc(m.num_joints ? m.num_joints : 1, NAME_LEN);
        if (d->names) {
            d->num_names = m.num_joints;
            for (int32_t j = 0; j < m.num_joints; j++) snprintf(d->names[j], NAME_LEN, "%s", m.joint_name[j]);
        }
        break;
    }
    logread_close(log);
}

static void usage(FILE *f)
{
    log_tool_usage(f, PROGRAM, "LOG CHANNEL [--prefix P]",
                   "Dumps one channel of an LCM log as CSV on stdout: a header line, then one row per\n"
                   "message. CHANNEL is RIG_STATE, RIG_COMMAND, RIG_JOINT_TARGET, RIG_PROBE_TARGET or RIG_STATUS; the\n"
                   "channel read is P + CHANNEL.\n"
                   "  --prefix P   channel prefix of the rig (channel_prefix in its config)\n"
                   "  --help       this text\n"
                   "Exit status: 0 ok, 1 log or data error, 2 bad usage.\n");
}

/* The command line: log_path, *KIND and *PREFIX set and true, or false with the exit status in
 * *STATUS (0 after --help, 2 after a usage message). */
static bool take_options(int argc, char **argv, const char **kind, const char **prefix, int *status)
{
    static const struct option options[] = {
        { "prefix", required_argument, NULL, 'p' },
        { "help", no_argument, NULL, 'h' },
        { NULL, 0, NULL, 0 },
    };
    *status = 2;
    int c;
    while ((c = getopt_long(argc, argv, "h", options, NULL)) != -1) {
        switch (c) {
        case 'p': *prefix = optarg; break;
        case 'h':
            usage(stdout);
            *status = 0;
            return false;
        default: usage(stderr); return false;
        }
    }
    if (argc - optind != 2) {
        usage(stderr);
        return false;
    }
    log_path = argv[optind];
    *kind = argv[optind + 1];
    return true;
}

/* The printer of channel KIND, or NULL after a message listing the channels there are. */
static printer_t find_printer(const char *kind)
{
    for (size_t i = 0; i < NUM_KINDS; i++)
        if (strcmp(kind, kinds[i].name) == 0) return kinds[i].print;
    fprintf(stderr, "%s: unknown channel '%s' (supported:", PROGRAM, kind);
    for (size_t i = 0; i < NUM_KINDS; i++) fprintf(stderr, "%s %s", i ? "," : "", kinds[i].name);
    fprintf(stderr, "; the prefix goes in --prefix)\n");
    return NULL;
}

typedef struct {
    dump_t dump;
    printer_t print;
    const char *channel;
    int64_t rows;
} channel_dump_t;

static int print_event(void *user, const logread_event_t *ev)
{
    channel_dump_t *c = user;
    if (strcmp(ev->channel, c->channel) != 0) return 0;
    c->dump.eventnum = ev->eventnum;
    int rc = c->print(&c->dump, c->channel, ev->data, ev->datalen);
    c->rows += rc == 0;
    return rc;
}

/* CHANNEL of the log as CSV on stdout with PRINT: 0, or -1 after a message. */
static int dump_channel(printer_t print, const char *channel, const char *state_channel)
{
    channel_dump_t c = { .dump = { .names = NULL, .num_names = 0, .num_joints = -1 },
                         .print = print,
                         .channel = channel };
    if (print != print_state) prescan_names(&c.dump, state_channel);
    int64_t events = 0;
    bool damaged = false;
    /* A damaged log is said where the damage starts; the events before it count (a logger
     * killed mid-write tears its last event), but with none at all it is not an LCM log. */
    int rc = log_tool_read(PROGRAM, log_path, print_event, &c, &events, &damaged);
    if (rc == 0 && damaged && events == 0) rc = -1;
    free(c.dump.names);

    /* An absent channel is an error, not an empty CSV: without a first message there is no
     * joint count for the header, and in a test it almost always means a process did not run. */
    if (rc == 0 && c.rows == 0) {
        fprintf(stderr, "%s: %s: no messages on %s (%" PRId64 " events in the log)\n", PROGRAM, log_path, channel,
                events);
        rc = -1;
    }
    return rc;
}

int main(int argc, char **argv)
{
    const char *prefix = "", *kind;
    int status;
    if (!take_options(argc, argv, &kind, &prefix, &status)) return status;
    printer_t print = find_printer(kind);
    if (!print) return 1;
    char channel[BUS_CHANNEL_LEN], state_channel[BUS_CHANNEL_LEN];
    bus_channel(channel, prefix, kind);
    bus_channel(state_channel, prefix, "RIG_STATE");

    int rc = dump_channel(print, channel, state_channel);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "%s: writing stdout: %s\n", PROGRAM, strerror(errno));
        rc = -1;
    }
    return rc == 0 ? 0 : 1;
}
