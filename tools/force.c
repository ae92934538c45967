/* rig-force: sends one RIG_FORCE to a simulated plant, as a scenario tool or a person would.
 *   rig-force [--lcm-url URL] [--prefix P] [--utime US] [--key FILE] [--record FILE] NAME=VALUE [NAME=VALUE ...]
 * NAME is a force of the rig's model (e.g. Z_F for exo2, F_x for twolink), VALUE in N (N m).
 * It takes effect at --utime (the state time base; default: now, wall clock) and holds until
 * the next RIG_FORCE names it again. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/limits.h"
#include "one_shot.h"
#include "rig_force_t.h"
#include "core/tick.h"

#define MAX_VALUES LIMIT_FORCES /* the components a model takes */

static int usage(FILE *out, int rc)
{
    fprintf(out, "usage: rig-force [--lcm-url URL] [--prefix P] [--utime US] [--key FILE] [--record FILE]\n"
                 "                 NAME=VALUE [NAME=VALUE ...]\n"
                 "Sends one RIG_FORCE (N or N m per named component) to a simulated plant (--key: the\n"
                 "rig's bus.auth_key, which an authenticated bus needs).\n"
                 "--record FILE: the message sent is also added to the LCM log FILE (a run's records/,\n"
                 "merged by scripts/launch.sh into its log.lcm).\n");
    return rc;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = "", *key = NULL, *record = NULL;
    int64_t utime = tick_wall_us();
    static char names[MAX_VALUES][32];
    char *name_ptr[MAX_VALUES];
    double values[MAX_VALUES];
    int n = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) return usage(stdout, 0);
        else if (!strcmp(a, "--lcm-url") && i + 1 < argc) url = argv[++i];
        else if (!strcmp(a, "--prefix") && i + 1 < argc) prefix = argv[++i];
        else if (!strcmp(a, "--key") && i + 1 < argc) key = argv[++i];
        else if (!strcmp(a, "--record") && i + 1 < argc) record = argv[++i];
        else if (!strcmp(a, "--utime") && i + 1 < argc) utime = strtoll(argv[++i], NULL, 10);
        else {
            const char *eq = strchr(a, '=');
            char *end;
            double v = eq ? strtod(eq + 1, &end) : NAN;
            if (!eq || eq == a || eq - a >= 32 || *end || !isfinite(v) || n == MAX_VALUES) {
                fprintf(stderr, "rig-force: '%s': expected NAME=VALUE with a finite number\n", a);
                return usage(stderr, 2);
            }
            snprintf(names[n], sizeof names[n], "%.*s", (int)(eq - a), a);
            name_ptr[n] = names[n];
            values[n++] = v;
        }
    }
    if (n == 0) return usage(stderr, 2);
    rig_force_t msg = { .utime = utime, .seq = 0, .num_values = n, .name = name_ptr, .value = values };
    static uint8_t buf[4096];
    int len = rig_force_t_encode(buf, 0, sizeof buf, &msg);
    return one_shot_send("rig-force", url, prefix, key, SEAL_FORCE, "RIG_FORCE", buf, len, record);
}
