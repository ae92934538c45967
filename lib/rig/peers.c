#include "rig/peers.h"
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include "core/limits.h"
#include "core/tick.h"

#define ANSWER_GAP_US 10000 /* a flood of newcomers' hellos costs at most one answer per 10 ms */
#define ROLES_KNOWN (PEER_BIT(SEAL_PLANT) | PEER_BIT(SEAL_CONTROLLER) | PEER_BIT(SEAL_TELEOP))

static bool hello_valid(const msg_hello_t *h)
{
    return h->seq >= 0 && h->role > 0 && h->role < PEERS_MAX && (ROLES_KNOWN & PEER_BIT((unsigned)h->role)) &&
           h->rig[0] && h->pid > 0 && !((unsigned)(uint8_t)h->heard & ~ROLES_KNOWN) &&
           h->stream >= RIG_HELLO_T_STREAM_NONE && h->stream <= RIG_HELLO_T_STREAM_PROBE &&
           (h->stream_from_us == -1 || limit_time_ok(h->stream_from_us));
}

static bool same_sender(const peer_t *a, const seal_sender_t *who, const msg_hello_t *h)
{
    return seal_same(&a->who, who) && a->hello.pid == h->pid && !strcmp(a->hello.host, h->host);
}

/* A started before B (ties: the lower pid, then host): of two in conflict, A stays. */
static bool older(const msg_hello_t *a, const msg_hello_t *b)
{
    if (a->started_us != b->started_us) return a->started_us < b->started_us;
    if (a->pid != b->pid) return a->pid < b->pid;
    return strcmp(a->host, b->host) < 0;
}

static void on_hello(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    peers_t *p = user;
    int64_t now = tick_wall_us();
    seal_sender_t from;
    int len = seal_open(p->seal, SEAL_CH_HELLO, channel, rbuf->data, (int)rbuf->data_size, now, &from);
    if (len < 0) return; /* counted by the seal */
    msg_hello_t h;
    if (msg_hello_decode(&h, rbuf->data, len) || !hello_valid(&h)) {
        p->refused++;
        seal_refuse(p->seal, SEAL_CH_HELLO, SEAL_MALFORMED);
        return;
    }
    if (h.role == p->self.role && h.pid == p->self.pid && !strcmp(h.host, p->self.host)) return; /* our own */
    peer_t *slot = &p->peer[h.role];
    bool known = slot->heard_us && same_sender(slot, &from, &h);
    /* another rig under our prefix, a second process of our role, or of another role while the
     * first still speaks: not a peer */
    bool mine = strcmp(h.rig, p->self.rig) || h.role == p->self.role; /* a conflict of this process's */
    if (mine || (!known && slot->heard_us && now - slot->heard_us < PEERS_GONE_US)) {
        p->others++;
        p->other = (peer_t){ from, h, now };
        p->answer = true; /* so that a newcomer hears us before it starts */
        if (mine && p->claims && now < p->evictable_until_us && older(&h, &p->self) && !p->evicted) {
            p->evicted = true;
            p->evictor = p->other;
        }
        return;
    }
    *slot = (peer_t){ from, h, now };
    p->self.heard |= (int8_t)PEER_BIT((unsigned)h.role);
    if (!known) p->answer = true;
    if (p->on_peer) p->on_peer(p->user, &h);
}

int peers_init(peers_t *p, lcm_t *lcm, seal_t *seal, const char *prefix, seal_role_t role, const char *rig_name,
               bool lockstep, char err[ERR_LEN])
{
    memset(p, 0, sizeof *p);
    p->lcm = lcm, p->seal = seal;
    p->period_us = PEERS_WAITING_PERIOD_US;
    p->evictable_until_us = INT64_MAX; /* not started yet */
    bus_channel(p->channel, prefix, "RIG_HELLO");
    snprintf(p->prefix, sizeof p->prefix, "%s", prefix ? prefix : "");
    p->self = (msg_hello_t){ .role = (int8_t)role,
                             .pid = (int32_t)getpid(),
                             .started_us = tick_wall_us(),
                             .lockstep = lockstep,
                             .stream_from_us = -1 };
    snprintf(p->self.rig, sizeof p->self.rig, "%s", rig_name && rig_name[0] ? rig_name : "unnamed");
    if (gethostname(p->self.host, sizeof p->self.host - 1)) snprintf(p->self.host, sizeof p->self.host, "?");
    if (!lcm_subscribe(lcm, p->channel, on_hello, p)) {
        err_set(err, "cannot subscribe to %s", p->channel);
        return -1;
    }
    return 0;
}

void peers_set_stream(peers_t *p, int8_t kind, int64_t from_us)
{
    p->self.stream = kind;
    p->self.stream_from_us = from_us;
}

void peers_process(peers_t *p, int64_t wall_us)
{
    bool answer = p->answer && wall_us - p->last_answer_us >= ANSWER_GAP_US;
    if (!p->lcm || (!answer && wall_us < p->next_us)) return; /* not started (peers_init) */
    p->answer = false;
    p->last_answer_us = wall_us;
    p->next_us = wall_us + p->period_us;
    p->self.utime = wall_us;
    uint8_t buf[512];
    int n = msg_hello_encode(&p->self, buf, sizeof buf);
    if (n > 0 && seal_publish(p->seal, p->lcm, p->channel, buf, n, wall_us) < 0) p->publish_errno = errno ? errno : EIO;
    else if (n > 0) p->publish_errno = 0;
    p->self.seq++;
}

unsigned peers_heard(const peers_t *p) { return (unsigned)(uint8_t)p->self.heard; }

/* The roles of ROLES (and this process) that peer R, one of them, has not heard yet. */
static unsigned unheard_by(const peers_t *p, unsigned roles, unsigned r)
{
    unsigned need = (roles | PEER_BIT((unsigned)p->self.role)) & ROLES_KNOWN & ~PEER_BIT(r);
    return need & ~(unsigned)(uint8_t)p->peer[r].hello.heard;
}

bool peers_complete(const peers_t *p, unsigned roles)
{
    for (unsigned r = 1; r < PEERS_MAX; r++)
        if (roles & PEER_BIT(r) && r != (unsigned)p->self.role && (!p->peer[r].heard_us || unheard_by(p, roles, r)))
            return false;
    return true;
}

int peers_parse_roles(const char *list, unsigned *bits, char err[ERR_LEN])
{
    *bits = 0;
    for (const char *s = list; *s;) {
        size_t n = strcspn(s, ",");
        unsigned bit = 0;
        for (unsigned r = 1; r < PEERS_MAX; r++)
            if (strlen(seal_role_name((seal_role_t)r)) == n && !strncmp(s, seal_role_name((seal_role_t)r), n))
                bit = PEER_BIT(r);
        if (!bit) {
            err_set(err, "'%.*s' is not a role (plant, controller, teleop)", (int)n, s);
            return -1;
        }
        *bits |= bit;
        s += n + (s[n] == ',');
    }
    return 0;
}

/* "controller, teleop" for the roles of BITS. */
static const char *role_list(unsigned bits, char out[64])
{
    out[0] = 0;
    for (unsigned r = 1; r < PEERS_MAX; r++)
        if (bits & PEER_BIT(r))
            snprintf(out + strlen(out), 64 - strlen(out), "%s%s", out[0] ? ", " : "", seal_role_name((seal_role_t)r));
    return out;
}

static void say_timeout(const peers_t *p, unsigned roles, int64_t timeout_us, const char *url, char err[ERR_LEN])
{
    char missing[64], heard[64], why[200] = "";
    unsigned absent = roles & ~peers_heard(p) & ~PEER_BIT((unsigned)p->self.role);
    if (!absent) { /* all heard; one of them has not heard the rest yet */
        for (unsigned r = 1; r < PEERS_MAX; r++)
            if (roles & PEER_BIT(r) && r != (unsigned)p->self.role) {
                unsigned lacks = unheard_by(p, roles, r);
                if (lacks) {
                    char l[64];
                    err_set(err, "%s: the %s (host %s) has not heard %s within %.1f s: is every host on the same URL?",
                            url, seal_role_name((seal_role_t)r), p->peer[r].hello.host, role_list(lacks, l),
                            (double)timeout_us / 1e6);
                    return;
                }
            }
    }
    if (strstr(url, "ttl=0"))
        snprintf(why, sizeof why, "ttl=0 keeps every datagram on this host (ttl=1 for peers on other hosts); ");
    else if (p->publish_errno)
        snprintf(why, sizeof why, "sending fails (%s): no route for multicast? (ip route add 224.0.0.0/4 dev IFACE); ",
                 strerror(p->publish_errno));
    err_set(err,
            "no %s heard on %s (%s) within %.1f s (heard: %s); %sis it started, on the same URL (group and port) and "
            "rig.channel_prefix, with a multicast route on the interface facing it and UDP to the port let through? "
            "(docs/multihost.md)",
            role_list(absent, missing), url, p->channel, (double)timeout_us / 1e6,
            peers_heard(p) ? role_list(peers_heard(p), heard) : "nobody", why);
}

const char *peers_why(const peers_t *p, const char *url, char err[ERR_LEN])
{
    const msg_hello_t *o = &p->evictor.hello;
    err_set(err,
            "prefix '%s' on %s is taken: the %s of rig '%s' (host %s, pid %d) already runs under it; give this rig "
            "another rig.channel_prefix, or stop that one",
            p->prefix, url, seal_role_name((seal_role_t)o->role), o->rig, o->host, (int)o->pid);
    return err;
}

int peers_start(peers_t *p, unsigned roles, int64_t claim_us, int64_t timeout_us, const char *url, bool (*stop)(void),
                char err[ERR_LEN])
{
    int64_t start = tick_monotonic_us();
    p->period_us = PEERS_WAITING_PERIOD_US;
    p->claims = claim_us > 0;
    for (;;) {
        peers_process(p, tick_wall_us());
        if (p->evicted) {
            peers_why(p, url, err);
            return -1;
        }
        int64_t elapsed = tick_monotonic_us() - start;
        if (elapsed >= claim_us && peers_complete(p, roles)) break;
        if (elapsed >= timeout_us) {
            say_timeout(p, roles, timeout_us, url, err);
            return -1;
        }
        if (stop && stop()) return 1;
        bus_handle(p->lcm, 20000);
    }
    p->period_us = PEERS_PERIOD_US;
    p->next_us = tick_wall_us() + p->period_us;
    p->evictable_until_us = tick_wall_us() + PEERS_EVICTABLE_US;
    p->answer = true; /* the peers learn at once that we have heard them all */
    return 0;
}

void peers_json(FILE *f, const peers_t *p)
{
    fprintf(f, ",\"hello\":{\"heard\":%u,\"others\":%lld,\"refused\":%lld,\"evicted\":%s}", peers_heard(p),
            (long long)p->others, (long long)p->refused, p->evicted ? "true" : "false");
}
