/* rig-plant: the clock of the rig. Ticks at the rig's period, publishes RIG_STATE every tick,
 * and applies the RIG_COMMAND that answers it through the watchdog to the actuators of its
 * backend (plant.h): the simulated model (--backend sim, the default; real time or lockstep),
 * or CiA 402 drives on a CAN interface (--backend can [--iface NAME]; the SYNC is the tick; in
 * lockstep the virtual drives of rig-candrive follow the SYNC, a cycle per SYNC). */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "plant.h"
#include "core/outfile.h"

/* 0, or -1 after saying on stderr why the file is not whole. */
static int write_stats(const plant_t *p, const void *backend_ctx, const char *path)
{
    char err[ERR_LEN];
    FILE *f = outfile_open(path, err);
    if (!f) {
        fprintf(stderr, "rig-plant: --stats %s\n", err);
        return -1;
    }
    fprintf(f, "{\"process\":\"plant\",\"backend\":\"%s\"", p->backend->name);
    const timing_named_t steps[] = { { "lateness", &p->lateness },
                                     { "command_latency", &p->command_latency },
                                     { "wake_to_publish", &p->wake_to_publish },
                                     { "integrate_after_wake", &p->integrate_after_wake },
                                     { "command_transit", &p->command_transit },
                                     { "lockstep_wait", &p->lockstep_wait },
                                     { "lockstep_tick", &p->lockstep_tick } };
    timing_json_each(f, steps, sizeof steps / sizeof steps[0]);
    fprintf(f, ",\"period_us\":%lld,\"published_span_us\":%lld", (long long)p->cfg.period_us,
            (long long)(p->last_publish_mono_us - p->first_publish_mono_us));
    fprintf(f, ",\"missed\":%lld,\"states\":%lld,\"rejected\":%lld,\"state_digest\":\"%016llx\"", (long long)p->missed,
            (long long)p->k + 1, (long long)p->wd.rejected, (unsigned long long)p->digest);
    p->backend->stats_json(backend_ctx, p, f);
    if (p->record_path) record_json((record_t *)&p->record, f);
    if (p->command_on_lane) lane_json(f, &p->command_lane);
    peers_json(f, &p->peers);
    fprintf(f, "}\n");
    if (outfile_close(f, path, err)) {
        fprintf(stderr, "rig-plant: --stats %s\n", err);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    static plant_t p; /* large histograms: static, not on the stack */
    static const char *const extra[] = { "--stats=FILE",   "--open-loop",  "--record=FILE",
                                         "--backend=NAME", "--iface=NAME", NULL };
    const cli_spec_t spec = { "rig-plant",
                              "Runs the rig's actuators (simulated, or CiA 402 drives on CAN) and "
                              "publishes RIG_STATE each tick.",
                              extra,
                              "  --backend NAME    sim (default): the rig's model; can: CiA 402 drives on CAN\n"
                              "                    (the rig file's can: section; --lockstep: rig-candrive only)\n"
                              "  --iface NAME      can: the CAN interface (default can.interface)\n"
                              "  --stats FILE      write timing statistics as JSON at exit\n"
                              "  --open-loop       sim: actuators follow the scenario's joint columns; no controller\n"
                              "  --record FILE     write every state published to an LCM log, real time or\n"
                              "                    lockstep (a subscriber such as lcm-logger may drop some on a\n"
                              "                    busy host); through a ring of record.ring_bytes\n" };
    cli_parse(&p.cli, &spec, argc, argv, &p.cfg);
    const char *backend = cli_extra(&p.cli, "--backend");
    if (!backend || !strcmp(backend, "sim")) p.backend = &plant_backend_sim;
    else if (!strcmp(backend, "can")) p.backend = &plant_backend_can;
    else {
        fprintf(stderr, "rig-plant: --backend %s: expected sim or can\n", backend);
        return 2;
    }
    if (p.backend == &plant_backend_can) {
        const char *sim_only = cli_extra(&p.cli, "--open-loop") ? "--open-loop: the sim backend's (no scenario "
                                                                  "drives real actuators)"
                                                                : NULL;
        if (sim_only) {
            fprintf(stderr, "rig-plant: --backend can: %s\n", sim_only);
            return 2;
        }
    } else if (cli_extra(&p.cli, "--iface")) {
        fprintf(stderr, "rig-plant: --iface: the CAN backend's (--backend can)\n");
        return 2;
    }
    if (cli_seal(&p.seal, SEAL_PLANT, &p.cfg, &spec)) return 2;
    p.record_path = cli_extra(&p.cli, "--record");
    if (cli_record(&p.record, &p.cli, &p.cfg, &spec)) return 1;
    if (!(p.lcm = cli_connect(&p.cli, &spec))) return 1;
    char ch_command[BUS_CHANNEL_LEN];
    bus_channel(ch_command, p.cfg.channel_prefix, "RIG_COMMAND");
    int on_lane = cli_lane_reader(&p.command_lane, &p.cli, &spec, &p.cfg, BUS_LANE_COMMAND, ch_command,
                                  plant_on_command, &p);
    if (on_lane < 0 || !(p.lcm_state = cli_lane(&p.cli, &spec, &p.cfg, p.lcm, BUS_LANE_STATE, false))) return 1;
    p.command_on_lane = on_lane;
    plant_init(&p);

    cli_ready(&p.cli, &spec);
    int rc = cli_peers(&p.peers, &p.cli, &spec, &p.cfg, p.lcm, &p.seal, SEAL_PLANT, NULL);
    if (rc) {
        plant_close_bus(&p);
        return rc < 0 ? 1 : 0;
    }
    void *backend_ctx = p.backend->open(&p, &rc);
    if (!backend_ctx) {
        fprintf(stderr, "rig-plant: %s\n", p.err);
        plant_close_bus(&p);
        return rc;
    }

    rc = p.backend->run(backend_ctx, &p);
    if (rc) fprintf(stderr, "rig-plant: %s\n", p.err);
    if (cli_peers_evicted(&p.peers, &p.cli, &spec)) rc = -1; /* the older one under the prefix stays */
    const char *stats = cli_extra(&p.cli, "--stats");
    if (stats && write_stats(&p, backend_ctx, stats)) rc = -1;
    fprintf(stderr, "rig-plant: %lld ticks (%lld of them slept through, not published), %lld commands refused\n",
            (long long)p.k + 1, (long long)p.missed, (long long)p.wd.rejected);
    if (record_close(&p.record) || p.record_failed) rc = -1; /* what was lost was said */
    p.backend->close(backend_ctx, &p);
    plant_close_bus(&p);
    return rc ? 1 : 0;
}
