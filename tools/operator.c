/* rig-operator: sends one RIG_OPERATOR action, as a lab operator would from a shell.
 *   rig-operator [--lcm-url URL] [--prefix P] [--key FILE] [--record FILE] enable|disable|estop|reset|law NAME
 * --key: the rig's bus key (bus.auth_key): on an authenticated bus only a sealed action acts
 * (an e-stop acts from anyone). */
#include <stdio.h>
#include <string.h>
#include "one_shot.h"
#include "rig_operator_t.h"
#include "core/tick.h"

static int usage(FILE *out, int rc)
{
    fprintf(out, "usage: rig-operator [--lcm-url URL] [--prefix P] [--key FILE] [--record FILE]\n"
                 "                    enable|disable|estop|reset|law NAME\n"
                 "Sends one action on RIG_OPERATOR to the controller and the plant (--key: the rig's\n"
                 "bus.auth_key, which an authenticated bus needs for every action but an e-stop).\n"
                 "--record FILE: the message sent is also added to the LCM log FILE (a run's records/,\n"
                 "merged by scripts/launch.sh into its log.lcm).\n");
    return rc;
}

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = "", *key = NULL, *record = NULL, *action = NULL, *law = "";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return usage(stdout, 0);
        else if (!strcmp(argv[i], "--lcm-url") && i + 1 < argc) url = argv[++i];
        else if (!strcmp(argv[i], "--prefix") && i + 1 < argc) prefix = argv[++i];
        else if (!strcmp(argv[i], "--key") && i + 1 < argc) key = argv[++i];
        else if (!strcmp(argv[i], "--record") && i + 1 < argc) record = argv[++i];
        else if (!action) action = argv[i];
        else if (!strcmp(action, "law") && !law[0]) law = argv[i];
        else return usage(stderr, 2);
    }
    static const struct {
        const char *name;
        int8_t action;
    } actions[] = {
        { "enable", RIG_OPERATOR_T_ACTION_ENABLE },  { "disable", RIG_OPERATOR_T_ACTION_DISABLE },
        { "estop", RIG_OPERATOR_T_ACTION_ESTOP },    { "reset", RIG_OPERATOR_T_ACTION_RESET },
        { "law", RIG_OPERATOR_T_ACTION_SELECT_LAW },
    };
    rig_operator_t op = { .utime = tick_wall_us(), .seq = 0, .action = 0, .law = (char *)law };
    for (size_t i = 0; action && i < sizeof actions / sizeof actions[0]; i++)
        if (!strcmp(action, actions[i].name)) op.action = actions[i].action;
    if (!op.action || (op.action == RIG_OPERATOR_T_ACTION_SELECT_LAW && !law[0])) {
        fprintf(stderr, "rig-operator: unknown or incomplete action '%s'\n", action ? action : "");
        return usage(stderr, 2);
    }
    uint8_t buf[256];
    int len = rig_operator_t_encode(buf, 0, sizeof buf, &op);
    if (len < 0) {
        fprintf(stderr, "rig-operator: law '%s': too long\n", law);
        return 2;
    }
    return one_shot_send("rig-operator", url, prefix, key, SEAL_OPERATOR, "RIG_OPERATOR", buf, len, record);
}
