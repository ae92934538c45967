/* outfile.h - a file a process writes at its end (--stats JSON): complete, or said to be not.
 * A full disk or an I/O error shows only at the last write or at close; a process that ignored
 * them left 0-byte files and exit 0 (issue 12, D12). */
#ifndef HILRIG_OUTFILE_H
#define HILRIG_OUTFILE_H

#include <stdio.h>
#include "core/err.h"

/* Opens PATH for writing; NULL with "PATH: cannot create: reason" in ERR. */
FILE *outfile_open(const char *path, char err[ERR_LEN]);
/* Flushes and closes F (always closed): 0, or -1 with "PATH: reason" in ERR when any write or
 * the close failed. */
int outfile_close(FILE *f, const char *path, char err[ERR_LEN]);

#endif
