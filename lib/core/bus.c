#include "core/bus.h"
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
                 "(or pass --lcm-url memq:// for a single process)",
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

int bus_handle(lcm_t *lcm, int64_t timeout_us)
{
    struct pollfd pfd = { .fd = lcm_get_fileno(lcm), .events = POLLIN };
    struct timespec ts = { timeout_us / 1000000, (timeout_us % 1000000) * 1000 };
    int n = ppoll(&pfd, 1, timeout_us < 0 ? NULL : &ts, NULL); /* ns resolution, unlike poll */
    if (n < 0) return errno == EINTR ? 0 : -1;
    if (n == 0) return 0;
    return lcm_handle(lcm) == 0 ? 1 : -1;
}

int bus_handle_until(lcm_t *lcm, int timer_fd)
{
    struct pollfd pfd[2] = { { .fd = timer_fd, .events = POLLIN }, { .fd = lcm_get_fileno(lcm), .events = POLLIN } };
    int n = ppoll(pfd, 2, NULL, NULL);
    if (n < 0) return errno == EINTR ? 0 : -1;
    if (pfd[0].revents & (POLLNVAL | POLLERR)) return -1; /* not a timer: it would never fire */
    if (pfd[0].revents & POLLIN) {
        uint64_t expirations;
        return read(timer_fd, &expirations, sizeof expirations) == (ssize_t)sizeof expirations || errno == EAGAIN ? 2
                                                                                                                  : -1;
    }
    return lcm_handle(lcm) == 0 ? 1 : -1;
}
