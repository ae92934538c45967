#include "core/outfile.h"
#include <errno.h>
#include <string.h>

FILE *outfile_open(const char *path, char err[ERR_LEN])
{
    FILE *f = fopen(path, "w");
    if (!f) err_set(err, "%s: cannot create: %s", path, strerror(errno));
    return f;
}

int outfile_close(FILE *f, const char *path, char err[ERR_LEN])
{
    errno = 0;
    int failed = fflush(f) != 0 || ferror(f);
    int saved = errno;
    if (fclose(f) != 0 && !failed) failed = 1, saved = errno;
    if (!failed) return 0;
    return err_set(err, "%s: not written whole: %s", path, saved ? strerror(saved) : "write error");
}
