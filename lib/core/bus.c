#include "core/bus.h"
#include "core/lane.h"
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

const char *bus_url(const char *explicit_url)
{
    if (explicit_url && *explicit_url) return explicit_url;
    const char *env = getenv("LCM_DEFAULT_URL");
    return env && *env ? env : BUS_DEFAULT_URL;
}

lcm_t *bus_open(const char *url, char err[ERR_LEN])
{
    lcm_t *lcm = lcm_create(url);
    if (lcm) return lcm;
    if (strncmp(url, "udpm://", 7) == 0)
        snprintf(err, ERR_LEN,
                 "cannot open LCM bus '%s': multicast is not routed; on a host without "
                 "a default route run 'sudo ip link set lo up && sudo ip route add 239.0.0.0/8 dev lo' "
                 "(one host), or route it on the interface facing the rig's other hosts: 'sudo ip route add "
                 "239.0.0.0/8 dev IFACE' (docs/multihost.md), or pass --lcm-url memq:// for a single process",
                 url);
    else
        snprintf(err, ERR_LEN,
                 "cannot open LCM bus '%s': unknown provider or bad URL "
                 "(udpm://ADDR:PORT?ttl=0, memq://, tcpq://HOST:PORT, file://PATH)",
                 url);
    return NULL;
}

const char *bus_channel(char out[BUS_CHANNEL_LEN], const char *prefix, const char *name)
{
    snprintf(out, BUS_CHANNEL_LEN, "%s%s", prefix ? prefix : "", name);
    return out;
}

int bus_lane_url(char out[BUS_URL_LEN], const char *url, int lane, char err[ERR_LEN])
{
    const char *colon = strncmp(url, "udpm://", 7) == 0 ? strchr(url + 7, ':') : NULL;
    char *end = NULL;
    long port = colon ? strtol(colon + 1, &end, 10) : -1;
    if (!colon || end == colon + 1 || (*end && *end != '?') || port < 1)
        return err_set(err, "bus.lanes: the URL '%s' is not udpm://ADDR:PORT[?OPTIONS] (lanes are ports beside it)",
                       url);
    if (port + lane > 65535)
        return err_set(err, "bus.lanes: the URL '%s': port %ld + lane %d is past 65535", url, port, lane);
    int n = snprintf(out, BUS_URL_LEN, "%.*s%ld%s", (int)(colon + 1 - url), url, port + lane, end);
    if (n >= BUS_URL_LEN) return err_set(err, "bus.lanes: the URL '%s' is too long (%d bytes)", url, n);
    return 0;
}

void bus_set_add(bus_set_t *s, lcm_t *lcm)
{
    if (!lcm || s->num == BUS_SET_MAX) return;
    for (int i = 0; i < s->num; i++)
        if (s->lcm[i] == lcm) return;
    s->lcm[s->num++] = lcm;
}

void bus_set_add_lane(bus_set_t *s, struct lane *lane)
{
    if (lane && s->num_lanes < BUS_SET_MAX) s->lane[s->num_lanes++] = lane;
}

int bus_set_handle(const bus_set_t *s, int other_fd, int64_t timeout_us)
{
    struct pollfd pfd[2 * BUS_SET_MAX + 1] = { { .fd = other_fd, .events = POLLIN } };
    for (int i = 0; i < s->num; i++) pfd[i + 1] = (struct pollfd){ .fd = lcm_get_fileno(s->lcm[i]), .events = POLLIN };
    for (int i = 0; i < s->num_lanes; i++)
        pfd[1 + s->num + i] = (struct pollfd){ .fd = s->lane[i]->fd, .events = POLLIN };
    struct timespec ts = { timeout_us / 1000000, (timeout_us % 1000000) * 1000 };
    int n = ppoll(pfd, (nfds_t)(1 + s->num + s->num_lanes), timeout_us < 0 ? NULL : &ts, NULL); /* ns, unlike poll */
    if (n < 0) return errno == EINTR ? 0 : -1;
    if (other_fd >= 0 && (pfd[0].revents & (POLLNVAL | POLLERR))) return -1; /* it would never be readable */
    if (pfd[0].revents & POLLIN) return 2;
    int handled = 0;
    for (int i = 0; i < s->num_lanes; i++) /* the hot lanes first */
        if (pfd[1 + s->num + i].revents & POLLIN) {
            int rc = lane_handle(s->lane[i]);
            if (rc < 0) return -1;
            handled |= rc;
        }
    for (int i = 0; i < s->num; i++)
        if (pfd[i + 1].revents & POLLIN) {
            if (lcm_handle(s->lcm[i])) return -1;
            handled = 1;
        }
    return handled;
}

int bus_handle(lcm_t *lcm, int64_t timeout_us)
{
    const bus_set_t one = { .lcm = { lcm }, .num = 1 };
    return bus_set_handle(&one, -1, timeout_us);
}

int bus_handle_until(const bus_set_t *s, int timer_fd)
{
    if (timer_fd < 0) return -1;
    int rc = bus_set_handle(s, timer_fd, -1);
    if (rc != 2) return rc;
    uint64_t expirations;
    return read(timer_fd, &expirations, sizeof expirations) == (ssize_t)sizeof expirations || errno == EAGAIN ? 2 : -1;
}
