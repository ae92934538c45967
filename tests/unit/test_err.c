/* The error convention (lib/core/err.h): one line, inside ERR_LEN bytes, -1 returned; a
 * wrapped message reads from the outside in. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "core/err.h"
#include <string.h>

typedef struct {
    char err[ERR_LEN];
    char guard[16];
} guarded_t;

static void guard_intact(const guarded_t *g)
{
    for (size_t i = 0; i < sizeof g->guard; i++) assert_int_equal(g->guard[i], 'G');
}

static void set_formats_one_line(void **state)
{
    guarded_t g;
    memset(&g, 'G', sizeof g);
    assert_int_equal(err_set(g.err, "%s: %s = %d: %s", "rig.yaml:3", "plant.k", 7, "out\nof\trange"), -1);
    assert_string_equal(g.err, "rig.yaml:3: plant.k = 7: out of range");
    guard_intact(&g);
}

static void set_truncates_inside_the_buffer(void **state)
{
    guarded_t g;
    memset(&g, 'G', sizeof g);
    char long_value[3 * ERR_LEN];
    memset(long_value, 'v', sizeof long_value - 1);
    long_value[sizeof long_value - 1] = '\0';
    assert_int_equal(err_set(g.err, "key = %s", long_value), -1);
    assert_int_equal(strlen(g.err), ERR_LEN - 1);
    assert_memory_equal(g.err, "key = vvv", 9);
    guard_intact(&g);
}

static void wrap_prefixes_the_context(void **state)
{
    guarded_t g;
    memset(&g, 'G', sizeof g);
    err_set(g.err, "law.alpha.K = -1: must be > 0");
    assert_int_equal(err_wrap(g.err, "%s", "config/flexarm.yaml"), -1);
    assert_string_equal(g.err, "config/flexarm.yaml: law.alpha.K = -1: must be > 0");
    assert_int_equal(err_wrap(g.err, "rig-controller"), -1);
    assert_string_equal(g.err, "rig-controller: config/flexarm.yaml: law.alpha.K = -1: must be > 0");
    guard_intact(&g);
}

/* a context as long as the buffer keeps its start and the buffer's end; the cause is cut */
static void wrap_truncates_inside_the_buffer(void **state)
{
    guarded_t g;
    memset(&g, 'G', sizeof g);
    char context[2 * ERR_LEN];
    memset(context, 'c', sizeof context - 1);
    context[sizeof context - 1] = '\0';
    err_set(g.err, "the cause");
    assert_int_equal(err_wrap(g.err, "%s", context), -1);
    assert_int_equal(strlen(g.err), ERR_LEN - 1);
    assert_int_equal(g.err[0], 'c');
    guard_intact(&g);
    /* and a full cause under a short context: the context first, the cause cut at the end */
    char cause[2 * ERR_LEN];
    memset(cause, 'x', sizeof cause - 1);
    cause[sizeof cause - 1] = '\0';
    err_set(g.err, "%s", cause);
    err_wrap(g.err, "file.yaml");
    assert_int_equal(strlen(g.err), ERR_LEN - 1);
    assert_memory_equal(g.err, "file.yaml: xxx", 14);
    guard_intact(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(set_formats_one_line),
        cmocka_unit_test(set_truncates_inside_the_buffer),
        cmocka_unit_test(wrap_prefixes_the_context),
        cmocka_unit_test(wrap_truncates_inside_the_buffer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
