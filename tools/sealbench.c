/* rig-sealbench: what the bus's seal (lib/core/seal.h) costs a message of the 1 kHz path, beside
 * what the path already does with it. For a RIG_STATE of the rig (--config) and its RIG_COMMAND:
 * the time to encode and decode each (the baseline), and to seal and open each on a bus with
 * and without a key (--key FILE; default a key drawn here). One JSON object on stdout, ns per
 * message (median of 21 rounds of --count messages).
 *   rig-sealbench --config FILE [--key FILE] [--count N] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/msg.h"
#include "core/seal.h"
#include "core/tick.h"
#include "rig/cli.h"

#define ROUNDS 21

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

typedef struct {
    uint8_t buf[MSG_MAX_BYTES + SEAL_BYTES];
    int len;
    msg_state_t state;
    msg_command_t command;
    seal_t tx, rx;
} bench_t;

/* ns per message of WHAT (0 encode+decode, 1 seal+open) over COUNT messages, median of ROUNDS */
static double measure(bench_t *b, int what, long count)
{
    double ns[ROUNDS];
    int64_t stamp = tick_wall_us();
    for (int r = 0; r < ROUNDS; r++) {
        int64_t t0 = tick_monotonic_us();
        for (long i = 0; i < count; i++) {
            if (what == 0) {
                b->state.seq = i;
                int n = msg_state_encode(&b->state, b->buf, MSG_MAX_BYTES);
                if (n < 0 || msg_state_decode(&b->state, b->buf, n)) return -1;
                n = msg_command_encode(&b->command, b->buf, MSG_MAX_BYTES);
                if (n < 0 || msg_command_decode(&b->command, b->buf, n)) return -1;
            } else {
                int n = seal_append(&b->tx, "RIG_STATE", b->buf, b->len, (int)sizeof b->buf, stamp);
                if (n < 0 || seal_open(&b->rx, SEAL_CH_STATE, "RIG_STATE", b->buf, n, stamp, NULL) != b->len) return -1;
            }
        }
        ns[r] = (double)(tick_monotonic_us() - t0) * 1e3 / (double)count / (what == 0 ? 2 : 1);
    }
    qsort(ns, ROUNDS, sizeof ns[0], compare);
    return ns[ROUNDS / 2];
}

int main(int argc, char **argv)
{
    static rig_config_t cfg;
    static cli_t cli;
    static const char *const extra[] = { "--key=FILE", "--count=N", NULL };
    const cli_spec_t spec = { "rig-sealbench", "Times the bus's seal on a message of the rig's 1 kHz path.", extra,
                              "  --key FILE        the bus key (default: one drawn here)\n"
                              "  --count N         messages a round (default 20000)\n" };
    cli_parse(&cli, &spec, argc, argv, &cfg);
    long count = cli_extra(&cli, "--count") ? atol(cli_extra(&cli, "--count")) : 20000;
    const char *key = cli_extra(&cli, "--key");
    static bench_t b;
    char err[ERR_LEN];
    char path[] = "/tmp/hilrig-sealbench-XXXXXX";
    if (!key) {
        int fd = mkstemp(path);
        FILE *f = fd < 0 ? NULL : fdopen(fd, "w");
        for (int i = 0; f && i < SEAL_KEY_BYTES; i++) fputc(rand() & 0xff, f);
        if (!f || fclose(f)) {
            fprintf(stderr, "rig-sealbench: cannot write a key in /tmp\n");
            return 1;
        }
        key = path;
    }
    const model_t *m = &cfg.model.model;
    b.state.num_joints = b.command.num_joints = m->nq;
    for (int j = 0; j < m->nq; j++) snprintf(b.state.joint_name[j], MSG_NAME_LEN, "%s", m->joint_name[j]);
    b.state.num_refused = 3;
    b.len = msg_state_encode(&b.state, b.buf, MSG_MAX_BYTES);
    double codec = measure(&b, 0, count);
    double unkeyed = (seal_init(&b.tx, SEAL_PLANT, NULL, 1000000, err) ||
                      seal_init(&b.rx, SEAL_CONTROLLER, NULL, 1000000, err))
                         ? -1
                         : measure(&b, 1, count);
    if (seal_init(&b.tx, SEAL_PLANT, key, 1000000, err) || seal_init(&b.rx, SEAL_CONTROLLER, key, 1000000, err)) {
        fprintf(stderr, "rig-sealbench: %s\n", err);
        return 2;
    }
    double keyed = measure(&b, 1, count);
    if (key == path) remove(path);
    if (codec < 0 || unkeyed < 0 || keyed < 0) {
        fprintf(stderr, "rig-sealbench: a message did not come back whole\n");
        return 1;
    }
    printf("{\"rig\":\"%s\",\"state_bytes\":%d,\"encode_decode_ns\":%.1f,\"seal_open_unkeyed_ns\":%.1f,"
           "\"seal_open_keyed_ns\":%.1f,\"keyed_over_codec\":%.3g}\n",
           cfg.name, b.len, codec, unkeyed, keyed, keyed / codec);
    return 0;
}
