#include "keys.h"
#include <math.h>
#include <string.h>

#define DEG (M_PI / 180)

static key_action_t nudge(keys_t *k, double psi, double theta, double phi, double force)
{
    k->d[0] = psi, k->d[1] = theta, k->d[2] = phi, k->d[3] = force;
    return KEYS_NUDGE;
}

key_action_t keys_feed(keys_t *k, unsigned char c)
{
    const double s = KEYS_STEP_DEG * DEG, b = KEYS_BIG_DEG * DEG;
    if (k->escape == 1) { /* ESC seen: '[' or 'O' (application mode) go on */
        k->escape = (c == '[' || c == 'O') ? 2 : 0;
        return k->escape ? KEYS_NONE : KEYS_UNKNOWN;
    }
    if (k->escape == 2) {
        k->escape = 0;
        switch (c) {
        case 'A': return nudge(k, 0, s, 0, 0);
        case 'B': return nudge(k, 0, -s, 0, 0);
        case 'C': return nudge(k, s, 0, 0, 0);
        case 'D': return nudge(k, -s, 0, 0, 0);
        default: return KEYS_UNKNOWN;
        }
    }
    switch (c) {
    case 0x1b: k->escape = 1; return KEYS_NONE;
    case 'j': return nudge(k, -s, 0, 0, 0);
    case 'l': return nudge(k, s, 0, 0, 0);
    case 'J': return nudge(k, -b, 0, 0, 0);
    case 'L': return nudge(k, b, 0, 0, 0);
    case 'i': return nudge(k, 0, s, 0, 0);
    case 'k': return nudge(k, 0, -s, 0, 0);
    case 'I': return nudge(k, 0, b, 0, 0);
    case 'K': return nudge(k, 0, -b, 0, 0);
    case 'u': return nudge(k, 0, 0, -s, 0);
    case 'o': return nudge(k, 0, 0, s, 0);
    case 'U': return nudge(k, 0, 0, -b, 0);
    case 'O': return nudge(k, 0, 0, b, 0);
    case '+':
    case '=': return nudge(k, 0, 0, 0, KEYS_FORCE_N);
    case '-':
    case '_': return nudge(k, 0, 0, 0, -KEYS_FORCE_N);
    case ' ': return KEYS_ENGAGE;
    case 'r':
    case 'R': return KEYS_SYNC;
    case 'q':
    case 'Q':
    case 3: return KEYS_QUIT; /* 3: Ctrl-C in raw mode */
    default: return KEYS_UNKNOWN;
    }
}

void keys_apply(const keys_t *k, key_action_t action, pose_t *p, const pose_t *robot)
{
    if (action == KEYS_NUDGE) pose_nudge(p, k->d[0], k->d[1], k->d[2], k->d[3]);
    else if (action == KEYS_ENGAGE) p->engage = !p->engage;
    else if (action == KEYS_SYNC) p->psi = robot->psi, p->theta = robot->theta, p->phi = robot->phi;
}
