#include "rig/cli.h"
#include "core/bus.h"
#include "core/tick.h"
#include "rig/peers.h"
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *out, const cli_spec_t *spec)
{
    fprintf(out,
            "usage: %s --config FILE [options]\n"
            "%s\n\n"
            "  --config FILE     rig configuration (config/<rig>.yaml)\n"
            "  --set KEY=VALUE   override one configuration value (repeatable)\n"
            "  --scenario FILE   a YAML overlay of configuration keys (initial state, duration,\n"
            "                    plant.scenario profile ...); --set still overrides it\n"
            "  --lcm-url URL     LCM bus (default $LCM_DEFAULT_URL, else %s)\n"
            "  --lockstep        deterministic lockstep on the plant's sim time\n"
            "  --rt              ask for SCHED_FIFO priority 80 and mlockall\n"
            "  --wait-peers ROLES  before starting, wait until the rig's ROLES (plant,controller,teleop)\n"
            "                    are heard on the bus and have heard each other (bus.peer_timeout_us)\n"
            "  --print-config    print the configuration in effect (after --set) and exit\n"
            "  --help            this text\n"
            "%s",
            spec->program, spec->summary, BUS_DEFAULT_URL, spec->extra_help ? spec->extra_help : "");
}

static void bad_usage(const cli_spec_t *spec, const char *what, const char *arg)
{
    fprintf(stderr, "%s: %s: %s (see --help)\n", spec->program, what, arg);
    exit(2);
}

/* Returns 1 if NAME is an extra option taking a value, 0 if a flag, -1 if unknown. */
static int extra_kind(const cli_spec_t *spec, const char *name)
{
    for (const char *const *e = spec->extra; e && *e; e++) {
        size_t n = strcspn(*e, "=");
        if (strlen(name) == n && strncmp(*e, name, n) == 0) return (*e)[n] == '=';
    }
    return -1;
}

/* bus.lanes on a URL that cannot have them: said at the start, with the config's other faults. */
static int lanes_refused(const cli_t *cli, const rig_config_t *cfg, char err[ERR_LEN])
{
    const char *url = bus_url(cli->lcm_url);
    char lane_url[BUS_URL_LEN];
    if (!cfg->bus.lanes || strncmp(url, "memq://", 7) == 0) return 0;
    return bus_lane_url(lane_url, url, BUS_LANE_STATE, err) || bus_lane_url(lane_url, url, BUS_LANE_COMMAND, err);
}

void cli_parse(cli_t *cli, const cli_spec_t *spec, int argc, char **argv, rig_config_t *cfg)
{
    memset(cli, 0, sizeof *cli);
    bool print = false;
    const char *scenario = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *inline_value = NULL;
        char name[64];
        /* accept both "--opt value" and "--opt=value" */
        const char *eq = strncmp(a, "--", 2) == 0 ? strchr(a, '=') : NULL;
        snprintf(name, sizeof name, "%.*s", eq ? (int)(eq - a) : (int)strlen(a), a);
        if (eq) inline_value = eq + 1;
#define VALUE() \
    (inline_value ? inline_value : (i + 1 < argc ? argv[++i] : (bad_usage(spec, "missing value for", name), "")))
        if (!strcmp(name, "--help") || !strcmp(name, "-h")) {
            usage(stdout, spec);
            exit(0);
        } else if (!strcmp(name, "--config")) cli->config_path = VALUE();
        else if (!strcmp(name, "--set")) {
            if (cli->num_sets == CLI_MAX_SETS) bad_usage(spec, "too many --set options", a);
            cli->sets[cli->num_sets++] = VALUE();
        } else if (!strcmp(name, "--lcm-url")) cli->lcm_url = VALUE();
        else if (!strcmp(name, "--scenario")) scenario = VALUE();
        else if (!strcmp(name, "--lockstep")) cli->lockstep = true;
        else if (!strcmp(name, "--rt")) cli->realtime = true;
        else if (!strcmp(name, "--wait-peers")) {
            char err[ERR_LEN];
            if (peers_parse_roles(VALUE(), &cli->wait_peers, err)) bad_usage(spec, "--wait-peers", err);
        } else if (!strcmp(name, "--print-config")) print = true;
        else {
            int kind = extra_kind(spec, name);
            if (kind < 0) bad_usage(spec, "unknown option", a);
            if (cli->num_extra == CLI_MAX_EXTRA) bad_usage(spec, "too many options", a);
            cli->extra_name[cli->num_extra] = argv[i][0] == '-' && eq ? strdup(name) : a;
            cli->extra_value[cli->num_extra] = kind ? VALUE() : "";
            cli->num_extra++;
        }
#undef VALUE
    }
    if (!cli->config_path) bad_usage(spec, "missing option", "--config FILE");
    char err[ERR_LEN];
    if (scenario) { /* its keys go first, so that --set still has the last word */
        static char storage[16384];
        const char *sets[CLI_MAX_SETS];
        size_t n = 0;
        if (config_read_overlay(scenario, storage, sizeof storage, sets, CLI_MAX_SETS, &n, err) ||
            n + (size_t)cli->num_sets > CLI_MAX_SETS) {
            fprintf(stderr, "%s: --scenario: %s\n", spec->program, n ? "too many keys with --set" : err);
            exit(2);
        }
        memmove(cli->sets + n, cli->sets, sizeof cli->sets[0] * (size_t)cli->num_sets);
        memcpy(cli->sets, sets, sizeof sets[0] * n);
        cli->num_sets += (int)n;
    }
    if (rig_config_load(cfg, cli->config_path, cli->sets, (size_t)cli->num_sets, err) || lanes_refused(cli, cfg, err)) {
        fprintf(stderr, "%s: %s\n", spec->program, err);
        exit(2);
    }
    if (print) {
        rig_config_print(stdout, cfg);
        exit(0);
    }
}

const char *cli_extra(const cli_t *cli, const char *name)
{
    for (int i = 0; i < cli->num_extra; i++)
        if (!strcmp(cli->extra_name[i], name)) return cli->extra_value[i];
    return NULL;
}

static volatile sig_atomic_t stopping;

static void on_signal(int sig) { stopping = 1; }

void cli_catch_signals(void)
{
    /* no SA_RESTART: a blocked poll or sleep returns EINTR so loops see the flag at once */
    struct sigaction sa = { .sa_handler = on_signal };
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

bool cli_stopping(void) { return stopping; }

/* Opens URL; with RECEIVE its receive thread is started now. LCM's receive thread inherits the
 * scheduling of the thread that starts it: real time, so that other load does not delay the
 * rig's messages, but one step below the loop's own, so that a flood of datagrams (which keeps
 * that thread busy) cannot hold the loop off its tick: at one priority, SCHED_FIFO lets a busy
 * thread run on (issue 12, W5). */
static lcm_t *open_bus(const cli_t *cli, const cli_spec_t *spec, const char *url, bool receive)
{
    char err[ERR_LEN];
    bool rt = cli->realtime && receive && !tick_request_realtime(CLI_RT_PRIORITY - 1, err);
    if (cli->realtime && receive && !rt) fprintf(stderr, "%s: --rt: %s\n", spec->program, err);
    lcm_t *lcm = bus_open(url, err);
    if (!lcm) {
        fprintf(stderr, "%s: %s\n", spec->program, err);
        return NULL;
    }
    if (receive && lcm_get_fileno(lcm) < 0) fprintf(stderr, "%s: LCM could not start receiving\n", spec->program);
    if (rt && tick_request_realtime(CLI_RT_PRIORITY, err)) fprintf(stderr, "%s: --rt: %s\n", spec->program, err);
    return lcm;
}

lcm_t *cli_connect(const cli_t *cli, const cli_spec_t *spec)
{
    cli_catch_signals();
    return open_bus(cli, spec, bus_url(cli->lcm_url), true);
}

lcm_t *cli_lane(const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, lcm_t *bus, int lane, bool receive)
{
    const char *url = bus_url(cli->lcm_url);
    if (!cfg->bus.lanes || strncmp(url, "memq://", 7) == 0) return bus;
    char lane_url[BUS_URL_LEN], err[ERR_LEN];
    if (bus_lane_url(lane_url, url, lane, err)) {
        fprintf(stderr, "%s: %s\n", spec->program, err);
        return NULL;
    }
    return open_bus(cli, spec, lane_url, receive);
}

int cli_lane_reader(lane_t *l, const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, int lane,
                    const char *channel, lcm_msg_handler_t handler, void *user)
{
    const char *url = bus_url(cli->lcm_url);
    if (!cfg->bus.lanes || strncmp(url, "memq://", 7) == 0) return 0;
    char lane_url[BUS_URL_LEN], err[ERR_LEN];
    if (bus_lane_url(lane_url, url, lane, err) || lane_open(l, lane_url, channel, handler, user, err)) {
        fprintf(stderr, "%s: %s\n", spec->program, err);
        return -1;
    }
    return 1;
}

void cli_lane_close(lcm_t *lane, lcm_t *bus)
{
    if (lane && lane != bus) lcm_destroy(lane);
}

int cli_seal(seal_t *seal, seal_role_t role, const rig_config_t *cfg, const cli_spec_t *spec)
{
    char err[ERR_LEN];
    if (!seal_init(seal, role, cfg->bus.auth_key, cfg->bus.auth_window_us, err)) return 0;
    fprintf(stderr, "%s: bus.auth_key: %s\n", spec->program, err);
    return -1;
}

int cli_record(record_t *r, const cli_t *cli, const rig_config_t *cfg, const cli_spec_t *spec)
{
    const char *path = cli_extra(cli, "--record");
    char err[ERR_LEN];
    if (!path) return 0;
    /* lockstep: the loop writes (it may wait), no thread to wake each tick */
    if ((cli->lockstep ? record_open_in_loop : record_open)(r, path, cfg->record.ring_bytes, err)) {
        fprintf(stderr, "%s: --record %s\n", spec->program, err);
        return -1;
    }
    return 0;
}

int cli_peers(peers_t *p, const cli_t *cli, const cli_spec_t *spec, const rig_config_t *cfg, lcm_t *lcm, seal_t *seal,
              seal_role_t role, const cli_peers_t *how)
{
    char err[ERR_LEN];
    if (peers_init(p, lcm, seal, cfg->channel_prefix, role, cfg->name, cli->lockstep, err)) {
        fprintf(stderr, "%s: %s\n", spec->program, err);
        return -1;
    }
    if (how) {
        p->on_peer = how->on_peer, p->user = how->user;
        peers_set_stream(p, how->stream, how->stream_from_us);
    }
    int rc = peers_start(p, cli->wait_peers | (how ? how->wait : 0), cfg->bus.claim_us, cfg->bus.peer_timeout_us,
                         bus_url(cli->lcm_url), cli_stopping, err);
    if (rc < 0) fprintf(stderr, "%s: %s\n", spec->program, err);
    return rc;
}

bool cli_peers_evicted(const peers_t *p, const cli_t *cli, const cli_spec_t *spec)
{
    if (!p->evicted) return false;
    char why[ERR_LEN];
    fprintf(stderr, "%s: stopping: %s\n", spec->program, peers_why(p, bus_url(cli->lcm_url), why));
    return true;
}

void cli_ready(const cli_t *cli, const cli_spec_t *spec)
{
    fprintf(stderr, "%s: ready on %s (%s)\n", spec->program, bus_url(cli->lcm_url),
            cli->lockstep ? "lockstep" : "real time");
}
