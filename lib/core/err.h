/* err.h - the one error convention of the tree.
 *
 * A function that can fail returns -1 (or NULL) and leaves one line in a caller's buffer of
 * ERR_LEN bytes that names the cause: the file, key and value, the node and object, the
 * system call and errno. A caller that adds what it knows prefixes it with err_wrap, so the
 * line reads from the outside in:  "config/probe.yaml: model.motor: resistance = -1: ...". */
#ifndef HILRIG_ERR_H
#define HILRIG_ERR_H

#define ERR_LEN 512

/* Formats the message into ERR (control characters become spaces: one line). Returns -1. */
int err_set(char err[ERR_LEN], const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Prefixes ERR with the formatted context and ": ". Returns -1. */
int err_wrap(char err[ERR_LEN], const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
