/* log_tool.h - what the log tools (rig-summary, rig-logcsv, rig-logmerge) share: the usage text,
 * the log opened and read event by event with its damage said the one way (core/logread.h), and
 * arrays that grow. Every message starts "PROGRAM: ". Header-only: each tools/NAME.c is a program
 * of its own, linked from its one object (the Makefile), as tools/video_common.hh is for the
 * video tools. */
#ifndef HILRIG_LOG_TOOL_H
#define HILRIG_LOG_TOOL_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include "core/logread.h"

/* "usage: PROGRAM SYNOPSIS", then HELP on stdout (--help), or on stderr where to find it. */
static inline void log_tool_usage(FILE *f, const char *program, const char *synopsis, const char *help)
{
    fprintf(f, "usage: %s %s\n", program, synopsis);
    if (f == stderr) fprintf(f, "Try '%s --help'.\n", program);
    else fputs(help, f);
}

/* The log, or NULL after a message naming it and the cause. */
static inline logread_t *log_tool_open(const char *program, const char *path)
{
    char err[ERR_LEN];
    logread_t *log = logread_open(path, err);
    if (!log) fprintf(stderr, "%s: %s\n", program, err);
    return log;
}

/* Where a damaged log stops, said the way every tool says it (a logger killed mid-write: the run
 * then ends earlier than it seems); the events before it count. */
static inline void log_tool_say_damage(const char *program, const logread_t *log)
{
    char line[ERR_LEN];
    if (logread_damaged(log)) fprintf(stderr, "%s: %s\n", program, logread_damage(log, line));
}

/* An event that does not decode (core/msg.h's bounded decoders; WHY is theirs, naming the field
 * and the byte), said the way every tool says it: -1. */
static inline int log_tool_undecoded(const char *program, const char *path, const logread_event_t *ev, const char *type,
                                     const char *why)
{
    fprintf(stderr, "%s: %s: event %lld on %s does not decode as %s: %s\n", program, path, (long long)ev->eventnum,
            ev->channel, type, why);
    return -1;
}

typedef int (*log_tool_reader_t)(void *user, const logread_event_t *ev);

/* Reads the log at PATH, each event to READ(USER, event) until it returns nonzero, and says
 * where the log is damaged if the reading got there. Returns READ's last value (0: the whole log
 * was read), or -1 after a message when the log cannot be opened. EVENTS and DAMAGED (either may
 * be NULL): the events read, and whether reading stopped at damage. */
static inline int log_tool_read(const char *program, const char *path, log_tool_reader_t read, void *user,
                                int64_t *events, bool *damaged)
{
    logread_t *log = log_tool_open(program, path);
    if (!log) return -1;
    int rc = 0;
    logread_event_t ev;
    while (rc == 0 && logread_next(log, &ev) == 1) rc = read(user, &ev);
    log_tool_say_damage(program, log);
    if (events) *events = logread_events(log);
    if (damaged) *damaged = logread_damaged(log);
    logread_close(log);
    return rc;
}

/* Makes room in *P, an array of *CAP elements of SIZE bytes, for NEED: the capacity doubled, or
 * FIRST to begin with. 0, or -1 after a message (out of memory; *P is kept). */
static inline int log_tool_grow(const char *program, void **p, size_t *cap, size_t need, size_t size, size_t first)
{
    if (need <= *cap) return 0;
    size_t cap2 = *cap ? 2 * *cap : first;
    void *q = realloc(*p, cap2 * size);
    if (!q) {
        fprintf(stderr, "%s: out of memory\n", program);
        return -1;
    }
    *p = q;
    *cap = cap2;
    return 0;
}

#endif
