#include "core/link_auth.h"
#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* crypto_auth's key and code sizes are the message's and the file's */
_Static_assert(crypto_auth_KEYBYTES == LINK_KEY_BYTES, "link key size");
_Static_assert(crypto_auth_BYTES == sizeof(((rig_probe_target_t *)0)->mac), "mac size");

#define LAYOUT "hilrig.probe_target.2" /* names the layout below: change it with the layout */
#define LAYOUT_BYTES (sizeof LAYOUT + 2 * 8 + 4 * 8 + 1 + 8)

static unsigned char *put_u64(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) *p++ = (unsigned char)(v >> (8 * i)); /* little-endian */
    return p;
}

static unsigned char *put_double(unsigned char *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v);
    return put_u64(p, v);
}

static void layout(const rig_probe_target_t *m, unsigned char out[LAYOUT_BYTES])
{
    memcpy(out, LAYOUT, sizeof LAYOUT);
    unsigned char *p = out + sizeof LAYOUT;
    p = put_u64(p, (uint64_t)m->utime);
    p = put_u64(p, (uint64_t)m->seq);
    p = put_double(p, m->psi);
    p = put_double(p, m->theta);
    p = put_double(p, m->phi);
    p = put_double(p, m->contact_force);
    *p++ = m->engage ? 1 : 0;
    put_u64(p, (uint64_t)m->next_utime);
}

int key_file_load(unsigned char key[LINK_KEY_BYTES], const char *path, const char *what, char err[ERR_LEN])
{
    if (sodium_init() < 0) return err_set(err, "libsodium failed to initialise");
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return err_set(err, "%s: cannot open the %s: %s", path, what, strerror(errno));
    struct stat st;
    int rc = -1;
    if (fstat(fd, &st)) err_set(err, "%s: %s", path, strerror(errno));
    else if (st.st_mode & (S_IRWXG | S_IRWXO))
        err_set(err, "%s: the %s is readable by others (mode %03o): chmod 600 %s", path, what,
                (unsigned)(st.st_mode & 0777), path);
    else if (st.st_size != LINK_KEY_BYTES)
        err_set(err, "%s: the %s has %lld bytes, it must have %d (head -c %d /dev/urandom > %s)", path, what,
                (long long)st.st_size, LINK_KEY_BYTES, LINK_KEY_BYTES, path);
    else if (read(fd, key, LINK_KEY_BYTES) != LINK_KEY_BYTES) err_set(err, "%s: short read of the %s", path, what);
    else rc = 0;
    close(fd);
    return rc;
}

int link_key_load(link_key_t *k, const char *path, char err[ERR_LEN])
{
    return key_file_load(k->key, path, "link key", err);
}

void link_sign(const link_key_t *k, rig_probe_target_t *m)
{
    unsigned char bytes[LAYOUT_BYTES];
    layout(m, bytes);
    crypto_auth((unsigned char *)m->mac, bytes, sizeof bytes, k->key);
}

bool link_unsigned(const rig_probe_target_t *m)
{
    unsigned char any = 0;
    for (size_t i = 0; i < sizeof m->mac; i++) any |= (unsigned char)m->mac[i];
    return !any;
}

bool link_verify(const link_key_t *k, const rig_probe_target_t *m)
{
    unsigned char bytes[LAYOUT_BYTES];
    layout(m, bytes);
    return crypto_auth_verify((const unsigned char *)m->mac, bytes, sizeof bytes, k->key) == 0;
}
