/* teleop/script: CSV scripts written to a temporary folder, sampled against hand-computed
 * linear interpolation; every load error checked for its "FILE:LINE:" prefix. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "core/script.h"
#include "testing.h"

#define TOL 1e-12 /* interpolation of O(1) values: a few ulps */

static char err[ERR_LEN];

static int setup(void **state) { return tmpdir_make("script"); }
static int teardown(void **state) { return tmpdir_remove(); }

static void load_ok(script_t *s, const char *name, const char *text)
{
    const char *path = write_file(name, text);
    int rc = script_load(s, path, err);
    if (rc) print_error("%s\n", err);
    assert_int_equal(rc, 0);
}

/* Expects the load to fail with an error starting "PATH:LINE: " and holding WHAT. */
static void load_fails(const char *name, const char *text, int line, const char *what)
{
    script_t s;
    const char *path = write_file(name, text);
    memset(err, 0, sizeof err);
    assert_int_equal(script_load(&s, path, err), -1);
    char prefix[1040]; /* the path (write_file) and ":LINE: " */
    snprintf(prefix, sizeof prefix, "%s:%d: ", path, line);
    if (strncmp(err, prefix, strlen(prefix)) != 0) print_error("got \"%s\", want prefix \"%s\"\n", err, prefix);
    assert_int_equal(strncmp(err, prefix, strlen(prefix)), 0);
    assert_non_null(strstr(err, what));
    assert_null(s.time_us); /* nothing left allocated on failure */
    assert_null(s.value);
    script_free(&s); /* and freeing again is harmless */
}

/* Mid-segment value and slope of two joints vs hand computation:
 * a: 0 -> 4 over 2 s (slope 2/s), b: 10 -> 6 (slope -2/s); at 0.5 s a = 1, b = 9. */
static void interpolation_mid_segment(void **state)
{
    script_t s;
    load_ok(&s, "interp.csv", "time,a,b\n0,0,10\n2,4,6\n3,4,0\n");
    assert_int_equal(s.num_columns, 2);
    assert_string_equal(s.names[0], "a");
    assert_string_equal(s.names[1], "b");
    assert_int_equal(s.num_rows, 3);
    double out[2], rate[2];
    script_sample(&s, 500000, out, rate);
    assert_float_equal(out[0], 1.0, TOL);
    assert_float_equal(out[1], 9.0, TOL);
    assert_float_equal(rate[0], 2.0, TOL);
    assert_float_equal(rate[1], -2.0, TOL);
    /* second segment, 2.25 s: a flat at 4, b = 6 - 6 * 0.25 = 4.5, slope -6/s */
    script_sample(&s, 2250000, out, rate);
    assert_float_equal(out[0], 4.0, TOL);
    assert_float_equal(out[1], 4.5, TOL);
    assert_float_equal(rate[0], 0.0, TOL);
    assert_float_equal(rate[1], -6.0, TOL);
    /* exactly on an inner row: that row's values; RATE may be NULL */
    script_sample(&s, 2000000, out, NULL);
    assert_float_equal(out[0], 4.0, TOL);
    assert_float_equal(out[1], 6.0, TOL);
    /* one microsecond into a segment: a = 2 * 1e-6 */
    script_sample(&s, 1, out, rate);
    assert_float_equal(out[0], 2e-6, TOL);
    assert_float_equal(rate[0], 2.0, TOL);
    script_free(&s);
}

/* Before the first row: the first row's values, slope 0; after the last: the last row's. */
static void clamping(void **state)
{
    script_t s;
    load_ok(&s, "clamp.csv", "time,x\n1,3\n2,5\n");
    double out, rate;
    script_sample(&s, 999999, &out, &rate);
    assert_float_equal(out, 3.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, -5000000, &out, &rate);
    assert_float_equal(out, 3.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, 2000000, &out, &rate); /* at the last row */
    assert_float_equal(out, 5.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, 60000000, &out, &rate);
    assert_float_equal(out, 5.0, 0);
    assert_float_equal(rate, 0.0, 0);
    assert_int_equal(script_end_us(&s), 2000000);
    script_free(&s);

    /* a single-row script is constant everywhere */
    load_ok(&s, "one.csv", "time,x\n0.5,7\n");
    script_sample(&s, 0, &out, &rate);
    assert_float_equal(out, 7.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, 500000, &out, &rate);
    assert_float_equal(out, 7.0, 0);
    script_sample(&s, 900000, &out, &rate);
    assert_float_equal(out, 7.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_free(&s);
}

/* A step: rows (1 s, 2) and (1 s, 5). Just before, the ramp 0 -> 2 (slope 2/s); at exactly
 * 1 s the later row (5) holds with slope 0, not the ramp's 2 nor the earlier row's 2. */
static void step_later_row_wins(void **state)
{
    script_t s;
    load_ok(&s, "step.csv", "time,x\n0,0\n1,2\n1,5\n2,5\n");
    double out, rate;
    script_sample(&s, 999999, &out, &rate);
    assert_float_equal(out, 2.0 * 0.999999, TOL);
    assert_float_equal(rate, 2.0, TOL);
    script_sample(&s, 1000000, &out, &rate);
    assert_float_equal(out, 5.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, 1500000, &out, &rate);
    assert_float_equal(out, 5.0, 0);
    script_free(&s);

    /* three rows at one time: the last of them wins; a step as the final row too */
    load_ok(&s, "step3.csv", "time,x\n0,0\n1,1\n1,2\n1,3\n");
    script_sample(&s, 1000000, &out, &rate);
    assert_float_equal(out, 3.0, 0);
    assert_float_equal(rate, 0.0, 0);
    script_sample(&s, 500000, &out, &rate);
    assert_float_equal(out, 0.5, TOL);
    assert_float_equal(rate, 1.0, TOL);
    script_free(&s);
}

/* Seconds become integer microseconds rounded to nearest, exactly: 0.1 s is 100000 us, and
 * 0.256229 s is 256229 us although 0.256229 * 1e6 is 256228.99999999997 in double (so is
 * 1.000997 * 1e6 = 1000996.9999999999): truncating instead of rounding would be 1 us short. */
static void times_in_exact_microseconds(void **state)
{
    script_t s;
    load_ok(&s, "times.csv", "time,x\n0,0\n0.000001,0\n0.1,0\n0.256229,0\n0.3,0\n1.000997,0\n1.234567,0\n2.5e1,0\n");
    const int64_t expect[] = { 0, 1, 100000, 256229, 300000, 1000997, 1234567, 25000000 };
    assert_int_equal(s.num_rows, 8);
    for (int i = 0; i < 8; i++) assert_int_equal(s.time_us[i], expect[i]);
    assert_int_equal(script_end_us(&s), 25000000);
    script_free(&s);
}

/* '#' lines, blank lines, whitespace-only lines and CRLF endings are skipped; the comment
 * before the header does not shift the header; values keep full precision. */
static void comments_blank_lines_crlf(void **state)
{
    script_t s;
    load_ok(&s, "comments.csv",
            "# a script\n\ntime,R1\r\n# between\n   \n\t\n0,0.17453292519943295\r\n\n1, -2.5\n# end\n");
    assert_int_equal(s.num_columns, 1);
    assert_string_equal(s.names[0], "R1");
    assert_int_equal(s.num_rows, 2);
    assert_int_equal(s.time_us[0], 0);
    assert_int_equal(s.time_us[1], 1000000);
    assert_float_equal(s.value[0], 0.17453292519943295, 0);
    assert_float_equal(s.value[1], -2.5, 0);
    script_free(&s);
}

/* A comment line is skipped whole, however long: here one of 1026 characters whose tail
 * "2,9" (after 1023 characters, the reader's buffer) must not become a row. */
static void long_comment_line_is_skipped(void **state)
{
    static char text[4096];
    char pad[1023];
    memset(pad, 'x', sizeof pad - 1);
    pad[sizeof pad - 1] = '\0';
    snprintf(text, sizeof text, "time,x\n0,0\n#%s2,9\n3,0\n", pad); /* '#' + 1022 x + "2,9" */
    script_t s;
    load_ok(&s, "longcomment.csv", text);
    int rows = s.num_rows;
    double out;
    script_sample(&s, 1000000, &out, NULL); /* on the ramp 0 -> 0: 0, not 4.5 */
    script_free(&s);                        /* before asserting: no leak when it fails */
    assert_int_equal(rows, 2);
    assert_float_equal(out, 0.0, 0);
}

/* The maximum of SCRIPT_MAX_COLUMNS joints loads; one more is an error on the header line. */
static void column_limit(void **state)
{
    script_t s;
    load_ok(&s, "eight.csv", "time,a,b,c,d,e,f,g,h\n0,1,2,3,4,5,6,7,8\n");
    assert_int_equal(s.num_columns, SCRIPT_MAX_COLUMNS);
    double out[SCRIPT_MAX_COLUMNS];
    script_sample(&s, 0, out, NULL);
    for (int j = 0; j < SCRIPT_MAX_COLUMNS; j++) assert_float_equal(out[j], j + 1.0, 0);
    script_free(&s);
    load_fails("nine.csv", "time,a,b,c,d,e,f,g,h,i\n0,1,2,3,4,5,6,7,8,9\n", 1, "too many");
}

/* More rows than the first allocation (256) grow the arrays and keep every row. */
static void many_rows(void **state)
{
    static char text[64 * 1024];
    size_t n = (size_t)snprintf(text, sizeof text, "time,x\n");
    for (int i = 0; i < 1000; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "%d.%03d,%d\n", i / 1000, i % 1000, 3 * i);
    script_t s;
    load_ok(&s, "many.csv", text);
    assert_int_equal(s.num_rows, 1000);
    for (int i = 0; i < 1000; i++) {
        assert_int_equal(s.time_us[i], 1000 * i);
        assert_float_equal(s.value[i], 3.0 * i, 0);
    }
    double out, rate;
    script_sample(&s, 700500, &out, &rate); /* between rows 700 (2100) and 701 (2103) */
    assert_float_equal(out, 2101.5, 1e-9);
    assert_float_equal(rate, 3000.0, 1e-9);
    script_free(&s);
}

/* Header errors: first field not 'time', no joint column. */
static void error_missing_time_header(void **state)
{
    load_fails("hdr1.csv", "t,x\n0,1\n", 1, "time");
    load_fails("hdr2.csv", "# comment\n\n0,1\n1,2\n", 3, "time"); /* data where the header belongs */
    load_fails("hdr3.csv", "time\n0\n", 1, "no joint columns");
}

/* A value that is not a finite number, on the line it is on. */
static void error_non_numeric(void **state)
{
    load_fails("nan1.csv", "time,x\n0,1\n1,abc\n", 3, "expected time and one finite number per joint");
    load_fails("nan2.csv", "time,x\n0,nan\n", 2, "finite");
    load_fails("nan3.csv", "time,x\n0,inf\n", 2, "finite");
    load_fails("nan4.csv", "time,x\n0,1e999\n", 2, "finite");
    load_fails("nan5.csv", "time,x\nzero,1\n", 2, "finite");
    load_fails("nan6.csv", "time,x\n0,1.5x\n", 2, "finite"); /* trailing junk after a number */
}

/* Too few or too many columns for the header. */
static void error_column_count(void **state)
{
    load_fails("cols1.csv", "time,a,b\n0,1,2\n1,1\n", 3, "expected time and one finite number per joint");
    load_fails("cols2.csv", "time,a,b\n0,1,2,3\n", 2, "expected");
    load_fails("cols3.csv", "time,a\n0\n", 2, "expected");
    load_fails("cols4.csv", "time,a\n0,,1\n", 2, "expected");
}

/* Time going backwards (a step is equal times, allowed; smaller is not), or negative. */
static void error_time_backwards(void **state)
{
    load_fails("back.csv", "time,x\n0,0\n1,0\n1,1\n0.999999,1\n", 5, "time goes backwards");
    load_fails("neg.csv", "time,x\n-0.5,0\n", 2, "negative");
}

/* A header and no rows, or nothing at all: "no rows", still with FILE:LINE. */
static void error_no_rows(void **state)
{
    load_fails("norows.csv", "time,x\n# only a comment\n", 2, "no rows");
    load_fails("empty.csv", "", 0, "no rows");
}

/* A missing file names the path. */
static void error_missing_file(void **state)
{
    script_t s;
    char path[256], expect[512];
    snprintf(path, sizeof path, "%s/absent.csv", tmpdir);
    assert_int_equal(script_load(&s, path, err), -1);
    snprintf(expect, sizeof expect, "%s: cannot open: No such file or directory", path);
    assert_string_equal(err, expect);
}

/* The shipped demo script loads: 0 until the 10 degree step at 0.1 s, which then holds. */
static void shipped_demo_script(void **state)
{
    script_t s;
    assert_int_equal(script_load(&s, "config/probe-demo.csv", err), 0);
    assert_int_equal(s.num_columns, 1);
    assert_string_equal(s.names[0], "R1");
    double out, rate;
    script_sample(&s, 99999, &out, &rate);
    assert_float_equal(out, 0.0, 0);
    script_sample(&s, 100000, &out, &rate);
    assert_float_equal(out, 10.0 * M_PI / 180.0, 1e-15);
    assert_float_equal(rate, 0.0, 0);
    script_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(interpolation_mid_segment),
        cmocka_unit_test(clamping),
        cmocka_unit_test(step_later_row_wins),
        cmocka_unit_test(times_in_exact_microseconds),
        cmocka_unit_test(comments_blank_lines_crlf),
        cmocka_unit_test(long_comment_line_is_skipped),
        cmocka_unit_test(column_limit),
        cmocka_unit_test(many_rows),
        cmocka_unit_test(error_missing_time_header),
        cmocka_unit_test(error_non_numeric),
        cmocka_unit_test(error_column_count),
        cmocka_unit_test(error_time_backwards),
        cmocka_unit_test(error_no_rows),
        cmocka_unit_test(error_missing_file),
        cmocka_unit_test(shipped_demo_script),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
