/* cli.h - the options every process takes:
 *   --config FILE  --set KEY=VALUE (repeatable)  --lcm-url URL  --lockstep  --rt  --wait-peers ROLES  --help
 * Options a process adds of its own are passed through to it in order. */
#ifndef HILRIG_CLI_H
#define HILRIG_CLI_H

#include <stdbool.h>
#include <lcm/lcm.h>
#include "core/lane.h"
#include "core/record.h"
#include "core/seal.h"
#include "rig/peers.h"
#include "rig/rig_config.h"

#define CLI_MAX_SETS 64
#define CLI_MAX_EXTRA 16
#define CLI_RT_PRIORITY 80 /* --rt: the loop's SCHED_FIFO priority (LCM's receive thread: one below) */

typedef struct {
    const char *config_path;
    const char *sets[CLI_MAX_SETS];
    int num_sets;
    const char *lcm_url;
    bool lockstep;
    bool realtime;
    unsigned wait_peers; /* --wait-peers: PEER_BIT of each role to wait for */
    /* process-specific options: "--name" or "--name value", validated by the process */
    const char *extra_name[CLI_MAX_EXTRA];
    const char *extra_value[CLI_MAX_EXTRA];
    int num_extra;
} cli_t;

/* Each process describes its own options (NULL-terminated "--name" or "--name=VALUE" forms,
 * the latter taking a value) and its usage text. */
typedef struct {
    const char *program;
    const char *summary;      /* one line: what the process does */
    const char *const *extra; /* extra options, e.g. {"--script=FILE", NULL} */
    const char *extra_help;   /* lines describing them */
} cli_spec_t;

/* Parses ARGV and loads the config. On --help prints usage and exits 0; on bad usage or a bad
 * config prints one line to stderr and exits 2. */
void cli_parse(cli_t *cli, const cli_spec_t *spec, int argc, char **argv, rig_config_t *cfg);
/* The start every process shares: SIGINT/SIGTERM caught, real time asked for with --rt (a
 * refusal is said and the process goes on), the bus opened. NULL after a message on stderr. */
lcm_t *cli_connect(const cli_t *cli, const cli_spec_t *spec);
/* The handle that carries LANE (core/bus.h: BUS_LANE_STATE, BUS_LANE_COMMAND) beside BUS, the
 * rig's bus from cli_connect: BUS itself without bus.lanes, and on memq:// (one process, and
 * every handle a queue of its own). RECEIVE: the process subscribes to the lane (its receive
 * thread starts now); without, the handle only publishes and nothing it carries wakes the
 * process. NULL after a message on stderr naming the URL (lanes need udpm://ADDR:PORT). */
lcm_t *cli_lane(const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, lcm_t *bus, int lane, bool receive);
/* With bus.lanes on a udpm URL: opens L, LANE's socket read by the loop itself (core/lane.h: no
 * LCM receive thread), for CHANNEL's messages to HANDLER(rbuf, CHANNEL, USER), and returns 1;
 * without lanes 0 (the process subscribes on its bus); -1 after a message on stderr naming the
 * URL. */
int cli_lane_reader(lane_t *l, const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, int lane,
                    const char *channel, lcm_msg_handler_t handler, void *user);
/* Destroys LANE unless it is BUS. */
void cli_lane_close(lcm_t *lane, lcm_t *bus);
/* The process's seal as ROLE on the rig's bus (bus.auth_key, bus.auth_window_us of CFG).
 * 0, or -1 after a message on stderr naming the key file and the fault. */
int cli_seal(seal_t *seal, seal_role_t role, const rig_config_t *cfg, const cli_spec_t *spec);
/* --record FILE (an extra option of the process): opens R, the process's record of what it
 * publishes, with a ring of record.ring_bytes. 0 (also without --record: R then stays closed),
 * or -1 after a message on stderr naming the file. */
int cli_record(record_t *r, const cli_t *cli, const rig_config_t *cfg, const cli_spec_t *spec);
/* What a process adds to its hello and its wait (NULL: nothing). */
typedef struct {
    unsigned wait;                                     /* roles waited for beside --wait-peers */
    int8_t stream;                                     /* RIG_HELLO_T_STREAM_*: what it streams */
    int64_t stream_from_us;                            /* when the stream's first target takes effect */
    void (*on_peer)(void *user, const msg_hello_t *h); /* each hello of the rig's peers */
    void *user;
} cli_peers_t;
/* The process's hello on LCM as ROLE (rig/peers.h): listens bus.claim_us for another rig under
 * the prefix and, with --wait-peers (and HOW's roles), waits for those peers
 * (bus.peer_timeout_us). 0; 1 stopped by a signal; -1 after a message on stderr (another rig
 * under the prefix, the peers not heard). */
int cli_peers(peers_t *p, const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, lcm_t *lcm, seal_t *seal,
              seal_role_t role, const cli_peers_t *how);
/* True, after saying why on stderr ("PROGRAM: stopping: prefix ... is taken ..."), when P's process
 * was evicted: it started all the same beside an older one under its prefix (rig/peers.h). */
bool cli_peers_evicted(const peers_t *p, const cli_t *cli, const cli_spec_t *spec);
/* Says on stderr that the process listens (scripts/launch.sh waits for this line). */
void cli_ready(const cli_t *cli, const cli_spec_t *spec);

/* SIGINT and SIGTERM set a flag instead of killing the process; blocking waits return early. */
void cli_catch_signals(void);
bool cli_stopping(void);

/* Value of an extra option, or NULL. */
const char *cli_extra(const cli_t *cli, const char *name);

#endif
