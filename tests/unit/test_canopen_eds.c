/* lib/canopen's CiA 306 reader (co_eds) against the shipped EDS files and broken copies of them
 * made here, one fault each; the master's uses (co_master_node_uses) and rig-candrive's nodes
 * (co_node) checked against the files; the rig's glue (can_bus_check_eds, can_bus_node_from_eds).
 * The references are independent of the reader: the shipped files are compared with the
 * dictionary co_node builds (two descriptions written by hand, entry by entry, both ways) and
 * with CiA 301/402 values written out here; an error's line is found in the broken text by the
 * test itself. Run from the repository root (make test does). */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "canopen/co_eds.h"
#include "canopen/co_master.h"
#include "canopen/co_node.h"
#include "rig/can_bus.h"
#include "testing.h"

#define DRIVE_EDS "config/eds/hilrig-drive.eds"
#define GAUGES_EDS "config/eds/hilrig-gauges.eds"

static char err[ERR_LEN];
static char drive_text[64 * 1024], gauges_text[64 * 1024];
static co_eds_t eds;

static void read_text(const char *path, char *out, size_t size)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    size_t n = fread(out, 1, size - 1, f);
    out[n] = 0;
    fclose(f);
    assert_true(n > 0 && n < size - 1);
}

static int setup(void **state)
{
    read_text(DRIVE_EDS, drive_text, sizeof drive_text);
    read_text(GAUGES_EDS, gauges_text, sizeof gauges_text);
    return tmpdir_make("eds");
}

static int teardown(void **state) { return tmpdir_remove(); }

/* --- broken copies ---------------------------------------------------------------------------- */

static char text[128 * 1024];

/* TEXT := SRC with OLD (which must be in it, once from FROM on: a section header, or NULL for the
 * start) replaced by NEW. */
static void edit_in(const char *src, const char *from, const char *old, const char *new)
{
    const char *base = from ? strstr(src, from) : src;
    assert_non_null(base);
    const char *at = strstr(base, old);
    if (!at) fail_msg("'%s' not after '%s'", old, from ? from : "the start");
    snprintf(text, sizeof text, "%.*s%s%s", (int)(at - src), src, new, at + strlen(old));
}

/* TEXT := SRC without the section HEADER (from its header to the next one). */
static void drop_section(const char *src, const char *header)
{
    const char *at = strstr(src, header);
    assert_non_null(at);
    const char *next = strstr(at + 1, "\n[");
    snprintf(text, sizeof text, "%.*s%s", (int)(at - src), src, next ? next + 1 : "");
}

/* The line of the first line that starts with KEY after the line HEADER (HEADER itself for KEY NULL). */
static unsigned line_of(const char *t, const char *header, const char *key)
{
    const char *at = strstr(t, header);
    assert_non_null(at);
    if (key) {
        char k[64];
        snprintf(k, sizeof k, "\n%s", key);
        at = strstr(at, k);
        assert_non_null(at);
        at++;
    }
    unsigned line = 1;
    for (const char *c = t; c < at; c++) line += *c == '\n';
    return line;
}

/* Parses TEXT as NAME: the error must be one line, start with NAME:LINE: and hold every WORDS. */
static void expect_parse_error(const char *name, unsigned line, const char *words)
{
    assert_int_equal(co_eds_parse(&eds, name, text, strlen(text), err), -1);
    char head[128];
    snprintf(head, sizeof head, "%s:%u: ", name, line);
    if (strncmp(err, head, strlen(head)) || !strstr(err, words))
        fail_msg("expected '%s...%s', got '%s'", head, words, err);
    assert_null(strchr(err, '\n'));
    print_message("# %s\n", err);
}

/* --- the shipped files ------------------------------------------------------------------------ */

static const char *value_of(uint16_t index, uint8_t sub, int node, uint64_t *v)
{
    const co_eds_object_t *o = co_eds_find(&eds, index, sub);
    if (!o) return "no entry";
    return co_eds_value(&eds, o, node, v, err) == 1 ? NULL : "no value";
}

static void shipped_files_read(void **unused)
{
    assert_int_equal(co_eds_load(&eds, DRIVE_EDS, err), 0);
    /* CiA 301 / 402 by hand: a servo drive (0x0192 = 402, 0x0002 servo); the predefined connection
     * set's COB-IDs with $NODEID; the mapping entries index << 16 | sub << 8 | bits */
    struct {
        uint16_t index;
        uint8_t sub;
        uint64_t value;
    } want[] = {
        { 0x1000, 0, 0x00020192 }, { 0x1005, 0, 0x80 },       { 0x1017, 0, 100 },        { 0x1400, 1, 0x200 + 5 },
        { 0x1800, 1, 0x180 + 5 },  { 0x1801, 1, 0x280 + 5 },  { 0x1600, 1, 0x60400010 }, { 0x1600, 2, 0x60FF0020 },
        { 0x1A00, 1, 0x60410010 }, { 0x1A00, 2, 0x60640020 }, { 0x1A01, 1, 0x606C0020 }, { 0x1A01, 2, 0x60770010 },
        { 0x6060, 0, 9 },          { 0x1400, 0, 5 },
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        uint64_t v = 0;
        const char *why = value_of(want[i].index, want[i].sub, 5, &v);
        if (why || v != want[i].value)
            fail_msg("0x%04X:%u: %s, 0x%llX != 0x%llX", want[i].index, want[i].sub, why ? why : "value",
                     (unsigned long long)v, (unsigned long long)want[i].value);
    }
    const co_eds_object_t *t = co_eds_find(&eds, 0x6071, 0);
    assert_non_null(t);
    assert_int_equal(t->data_type, CO_DT_INTEGER16);
    assert_int_equal(t->access, CO_EDS_RW);
    assert_true(t->pdo_mapping);
    assert_int_equal(co_eds_find_object(&eds, 0x1600)->object_type, CO_EDS_RECORD);
    assert_null(co_eds_find(&eds, 0x1600, 9));
    assert_null(co_eds_find(&eds, 0x6060, 1));
    assert_int_equal(eds.baudrates, 0xF8); /* 125 .. 1000 kbit/s */
    co_eds_free(&eds);
    assert_int_equal(co_eds_load(&eds, GAUGES_EDS, err), 0);
    assert_int_equal(co_eds_find_object(&eds, 0x6401)->object_type, CO_EDS_ARRAY);
    uint64_t v;
    assert_null(value_of(0x1A00, 4, 10, &v));
    assert_int_equal(v, 0x64010410);
    assert_null(value_of(0x1000, 0, 10, &v));
    assert_int_equal(v, 0x00000194); /* CiA 404 */
    co_eds_free(&eds);
}

/* The drive as rig-candrive builds it with the values of the EDS (written here, not read from it). */
static co_node_config_t drive_config(int8_t mode)
{
    return (co_node_config_t){ .id = 1,
                               .mode = mode,
                               .heartbeat_ms = 100,
                               .sync_period_us = 0,
                               .rpdo_timeout_ms = 0,
                               .torque_limit = 32000,
                               .velocity_limit = 1 << 30,
                               .sync_clock_index = 0x2100 };
}

static co_node_t node;
static co_txq_t node_tx;

static unsigned vars(const co_eds_t *e)
{
    unsigned n = 0;
    for (unsigned i = 0; i < e->count; i++)
        n += e->object[i].object_type != CO_EDS_ARRAY && e->object[i].object_type != CO_EDS_RECORD;
    return n;
}

static void shipped_files_are_the_nodes_dictionaries(void **unused)
{
    co_node_config_t nc = drive_config(CO_402_MODE_CSV);
    co_node_init(&node, &nc, &node_tx);
    assert_int_equal(co_eds_load(&eds, DRIVE_EDS, err), 0);
    int rc = co_eds_check_od(&eds, &node.od, 1, err);
    if (rc) fail_msg("%s", err);
    assert_int_equal(vars(&eds), node.od.count); /* both ways: as many entries */
    /* the node-ID in the COB-IDs: another node, the same file */
    nc.id = 127;
    co_node_init(&node, &nc, &node_tx);
    assert_int_equal(co_eds_check_od(&eds, &node.od, 127, err), 0);
    /* a CST drive maps 0x6071 by default: the CSV file is not its dictionary */
    nc = drive_config(CO_402_MODE_CST);
    co_node_init(&node, &nc, &node_tx);
    assert_int_equal(co_eds_check_od(&eds, &node.od, 1, err), -1);
    assert_non_null(strstr(err, "[6060] DefaultValue=9: node 1: 0x6060:0 (Modes of operation): the node's "
                                "dictionary holds 10 (0xA)"));
    co_eds_free(&eds);
    /* byte objects: the text of a string, the bytes of a domain, their type */
    nc = drive_config(CO_402_MODE_CSV);
    co_node_init(&node, &nc, &node_tx);
    const struct {
        const char *section, *old, *new, *key, *words;
    } bytes[] = {
        { "[1008]", "DefaultValue=hilrig virtual CiA 402 drive", "DefaultValue=hilrig virtual drive", "DefaultValue",
          "[1008] DefaultValue=hilrig virtual drive: node 1: 0x1008:0 (Manufacturer device name): the node's "
          "dictionary holds \"hilrig virtual CiA 402 drive\"" },
        { "[2110]", "DefaultValue=", "DefaultValue=00 ff", "DefaultValue",
          "[2110] DefaultValue=00 ff: node 1: 0x2110:0 (hilrig scratch domain (64 bytes, kept across NMT resets)): the "
          "node's dictionary holds 0 bytes" },
        { "[1009]", "DataType=0x0009", "DataType=0x000A", "DataType",
          "[1009] DataType=0x000A: node 1: 0x1009:0 (Manufacturer hardware version): OCTET_STRING, and the node's "
          "dictionary has a VISIBLE_STRING" },
    };
    for (size_t i = 0; i < sizeof bytes / sizeof bytes[0]; i++) {
        edit_in(drive_text, bytes[i].section, bytes[i].old, bytes[i].new);
        assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), i == 2 ? -1 : 0);
        if (i == 2) { /* "none (virtual device)" is no hexadecimal: the value is refused first */
            assert_non_null(strstr(err, "[1009] DefaultValue=none (virtual device): is not bytes in hexadecimal"));
            edit_in(drive_text, bytes[i].section, bytes[i].old, bytes[i].new);
            static char hex[sizeof text];
            snprintf(hex, sizeof hex, "%s", text);
            edit_in(hex, "[1009]", "DefaultValue=none (virtual device)", "DefaultValue=6e6f6e65");
            assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), 0);
        }
        assert_int_equal(co_eds_check_od(&eds, &node.od, 1, err), -1);
        char want[600];
        snprintf(want, sizeof want, "x.eds:%u: %s", line_of(text, bytes[i].section, bytes[i].key), bytes[i].words);
        assert_string_equal(err, want);
        co_eds_free(&eds);
    }

    co_node_config_t gc = { .id = 10, .num_inputs = 4, .heartbeat_ms = 100, .sync_clock_index = 0x2100 };
    co_node_init(&node, &gc, &node_tx);
    assert_int_equal(co_eds_load(&eds, GAUGES_EDS, err), 0);
    rc = co_eds_check_od(&eds, &node.od, 10, err);
    if (rc) fail_msg("%s", err);
    assert_int_equal(vars(&eds), node.od.count);
    gc.num_inputs = 5; /* a fifth gauge: not this amplifier */
    co_node_init(&node, &gc, &node_tx);
    assert_int_equal(co_eds_check_od(&eds, &node.od, 10, err), -1);
    assert_non_null(strstr(err, "[6401sub0] DefaultValue=4: node 10: 0x6401:0"));
    co_eds_free(&eds);
}

/* --- the master's uses ------------------------------------------------------------------------ */

static co_master_t master;
static co_txq_t master_tx;

static void make_master(bool lockstep, int8_t mode)
{
    co_master_config_t mc = { .bus = "test",
                              .bitrate = 1000000,
                              .period_us = 1000,
                              .boot_timeout_ms = 100,
                              .sdo_timeout_ms = 100,
                              .transition_timeout_ms = 100,
                              .tpdo_timeout_ms = 100,
                              .heartbeat_ms = 100,
                              .heartbeat_timeout_ms = 300,
                              .rpdo_timeout_ms = 20,
                              .lockstep = lockstep,
                              .sync_overflow = lockstep ? 240 : 0,
                              .sync_clock_index = 0x2100 };
    co_master_init(&master, &mc, &master_tx);
    assert_non_null(co_master_add_drive(&master, 1, mode, 32000, 1 << 30));
    assert_non_null(co_master_add_inputs(&master, 10, 4));
}

/* Checks the master's node I against TEXT (the drive's file, or a broken copy) as NAME. */
static int check_master_node(int i, const char *name, const char *t)
{
    co_eds_use_t use[CO_MASTER_USES_MAX];
    unsigned n = co_master_node_uses(&master.node[i], use, CO_MASTER_USES_MAX);
    assert_true(n > 0 && n < CO_MASTER_USES_MAX);
    if (co_eds_parse(&eds, name, t, strlen(t), err)) fail_msg("%s", err);
    int rc = co_eds_check_uses(&eds, master.node[i].id, use, n, err);
    co_eds_free(&eds);
    if (rc) print_message("# %s\n", err);
    return rc;
}

static void master_uses_pass_the_shipped_files(void **unused)
{
    const int8_t modes[] = { CO_402_MODE_CSV, CO_402_MODE_CST, CO_402_MODE_CSP };
    for (int lockstep = 0; lockstep < 2; lockstep++)
        for (int m = 0; m < 3; m++) {
            make_master(lockstep, modes[m]);
            co_eds_use_t use[CO_MASTER_USES_MAX];
            unsigned n = co_master_node_uses(&master.node[0], use, CO_MASTER_USES_MAX);
            /* by hand: the read of 0x1008; 0x6060; per PDO (CiA 301's procedure) COB-ID invalid, count 0,
             * 2 entries, count, type, timer, COB-ID; 0x1017, 0x1005, 0x1006; in lockstep 0x1019, 0x2100;
             * then the mapped objects: 2 in the RPDO, 2 + 2 in the TPDOs */
            assert_int_equal(n, 1 + 1 + 3 * 8 + 3 + 2 * lockstep + 6);
            assert_int_equal(use[0].index, 0x1008);
            assert_int_equal(use[0].kind, CO_EDS_SDO_READ);
            assert_true(use[0].optional);
            assert_int_equal(use[1].index, 0x6060);
            assert_int_equal(use[1].value, (uint32_t)(uint8_t)modes[m]);
            assert_int_equal(use[n - 6].kind, CO_EDS_RPDO);
            assert_int_equal(use[n - 6].index, 0x6040);
            assert_int_equal(use[n - 6].size, 2);
            assert_int_equal(use[n - 1].kind, CO_EDS_TPDO);
            assert_int_equal(use[n - 1].pdo, 2);
            assert_int_equal(use[n - 1].index, 0x6077);
            assert_int_equal(check_master_node(0, DRIVE_EDS, drive_text), 0);
            assert_int_equal(check_master_node(1, GAUGES_EDS, gauges_text), 0);
        }
}

/* A broken copy (in TEXT) checked against the master's drive (in MODE, in lockstep for 0x2100):
 * one error, NAME:LINE: and WORDS in it. */
static void expect_use_error(int8_t mode, unsigned line, const char *words)
{
    make_master(true, mode);
    static char copy[sizeof text];
    snprintf(copy, sizeof copy, "%s", text);
    assert_int_equal(check_master_node(0, "bad.eds", copy), -1);
    char head[64];
    snprintf(head, sizeof head, "bad.eds:%u: ", line);
    if (strncmp(err, head, strlen(head)) || !strstr(err, words))
        fail_msg("expected '%s...%s', got '%s'", head, words, err);
    assert_null(strchr(err, '\n'));
}

static void master_use_errors(void **unused)
{
    /* missing: the lockstep object */
    edit_in(drive_text, NULL, "[ManufacturerObjects]\nSupportedObjects=2\n1=0x2100\n2=0x2110\n",
            "[ManufacturerObjects]\nSupportedObjects=1\n1=0x2110\n");
    static char without[sizeof text];
    snprintf(without, sizeof without, "%s", text);
    drop_section(without, "[2100]");
    expect_use_error(CO_402_MODE_CSV, line_of(text, "[ManufacturerObjects]", NULL),
                     "[ManufacturerObjects]: node 1: 0x2100:0 (manufacturer-specific object): not in the EDS: the "
                     "master writes it by SDO (1)");
    /* one edit each: the section, the line and what it becomes, the drive's mode, the key whose line the
     * error names, and its words */
    const struct {
        const char *section, *old, *new;
        int8_t mode;
        const char *key, *words;
    } cases[] = {
        { "[6060]", "AccessType=rw", "AccessType=ro", CO_402_MODE_CSV, "AccessType", /* read-only, and written */
          "[6060] AccessType=ro: node 1: 0x6060:0 (Modes of operation) is not writable: the master writes it by "
          "SDO (9)" },
        { "[6040]", "DataType=0x0006", "DataType=0x0005", CO_402_MODE_CSV, "DataType", /* 8 bits, 16 mapped */
          "[6040] DataType=0x0005: node 1: 0x6040:0 (Controlword) is UNSIGNED8, 1 byte, and 2 bytes are mapped: the "
          "master maps it in RPDO1 (written by PDO)" },
        { "[6077]", "PDOMapping=1", "PDOMapping=0", CO_402_MODE_CST, "PDOMapping", /* not mappable */
          "[6077] PDOMapping=0: node 1: 0x6077:0 (Torque actual value) may not be mapped to a PDO: the master maps "
          "it in TPDO2 (read by PDO)" },
        { "[60FF]", "AccessType=rw", "AccessType=rwr", CO_402_MODE_CSV, "AccessType", /* process input only */
          "[60FF] AccessType=rwr: node 1: 0x60FF:0 (Target velocity) maps to TPDOs only" },
        { "[6060]", "HighLimit=10", "HighLimit=9", CO_402_MODE_CST, "HighLimit", /* CST is 10 */
          "[6060] HighLimit=9: node 1: 0x6060:0 (Modes of operation) does not take 10 (above the limit)" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        edit_in(drive_text, cases[i].section, cases[i].old, cases[i].new);
        expect_use_error(cases[i].mode, line_of(text, cases[i].section, cases[i].key), cases[i].words);
    }
    /* the device name: an optional read, refused only when there and not readable */
    edit_in(drive_text, "[1008]", "AccessType=const", "AccessType=wo");
    expect_use_error(CO_402_MODE_CSV, line_of(text, "[1008]", "AccessType"),
                     "[1008] AccessType=wo: node 1: 0x1008:0 (Manufacturer device name) is not readable: the master "
                     "reads it by SDO");
    co_eds_use_t name = { .index = 0x1234, .kind = CO_EDS_SDO_READ, .optional = true };
    assert_int_equal(co_eds_parse(&eds, "x.eds", drive_text, strlen(drive_text), err), 0);
    assert_int_equal(co_eds_check_uses(&eds, 1, &name, 1, err), 0);
    name.optional = false;
    assert_int_equal(co_eds_check_uses(&eds, 1, &name, 1, err), -1);
    assert_non_null(strstr(err, ": [OptionalObjects]: node 1: 0x1234:0 (object): not in the EDS: the master reads it"));
    co_eds_free(&eds);
    /* a sub-index the master writes that the record lacks */
    drop_section(drive_text, "[1400sub5]");
    static char fewer[sizeof text];
    snprintf(fewer, sizeof fewer, "%s", text);
    edit_in(fewer, "[1400]", "SubNumber=4", "SubNumber=3");
    expect_use_error(CO_402_MODE_CSV, line_of(text, "[1400]", NULL),
                     "[1400]: node 1: 0x1400:5 (RPDO communication parameter): no sub-index 5 in the EDS");
}

/* --- the file's own errors -------------------------------------------------------------------- */

static void parse_errors(void **unused)
{
    char want_nul[64];
    edit_in(drive_text, "[1017]", "DataType=0x0006\n", "DataType 0x0006\n");
    expect_parse_error("x.eds", line_of(text, "[1017]", "DataType"),
                       "DataType 0x0006: neither [SECTION] nor KEY=VALUE");
    edit_in(drive_text, "[1017]", "DataType=0x0006", "DataType=0x0017");
    expect_parse_error("x.eds", line_of(text, "[1017]", "DataType"),
                       "[1017] DataType=0x0017: not a data type of CiA 301");
    edit_in(drive_text, "[1017]", "AccessType=rw", "AccessType=rx");
    expect_parse_error("x.eds", line_of(text, "[1017]", "AccessType"), "[1017] AccessType=rx: not an access type");
    edit_in(drive_text, "[1017]", "AccessType=rw", "AccessType=RW"); /* any case */
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), 0);
    assert_int_equal(co_eds_find(&eds, 0x1017, 0)->access, CO_EDS_RW);
    co_eds_free(&eds);
    /* a second [1019] after the first */
    edit_in(drive_text, NULL, "[1400]\n", "[1019]\nParameterName=again\nDataType=0x0005\nAccessType=rw\n\n[1400]\n");
    expect_parse_error("x.eds", line_of(text, "[1400]", NULL) - 5, "[1019]: a second time (first at line");
    edit_in(drive_text, "[1400]", "SubNumber=4", "SubNumber=5");
    expect_parse_error("x.eds", line_of(text, "[1400]", "SubNumber"), "[1400] SubNumber=5: 4 sub-sections");
    /* listed, but no section */
    drop_section(drive_text, "[6061]");
    expect_parse_error("x.eds", line_of(text, "[OptionalObjects]", "17="),
                       "[OptionalObjects] 17=0x6061: listed, but no [6061]");
    /* a section, but not listed */
    edit_in(drive_text, "[OptionalObjects]", "SupportedObjects=23", "SupportedObjects=22");
    static char unlisted[sizeof text];
    snprintf(unlisted, sizeof unlisted, "%s", text);
    edit_in(unlisted, "[OptionalObjects]", "23=0x60FF\n", "");
    expect_parse_error("x.eds", line_of(text, "[60FF]", NULL), "[60FF]: not listed in [OptionalObjects]");
    /* the count of a list */
    edit_in(drive_text, "[OptionalObjects]", "SupportedObjects=23", "SupportedObjects=24");
    expect_parse_error("x.eds", line_of(text, "[OptionalObjects]", "SupportedObjects"),
                       "[OptionalObjects] SupportedObjects=24: 23 entries given");
    /* section names: neither [XXXX] nor [XXXXsubN]; a sub-index past 0xFF; compact storage */
    edit_in(drive_text, NULL, "[1017]\n", "[1017x]\n");
    expect_parse_error("x.eds", line_of(text, "[1017x]", NULL),
                       "[1017x]: not a section of CiA 306 (an object is [XXXX] or [XXXXsubN])");
    edit_in(drive_text, NULL, "[1400sub1]\n", "[1400sub100]\n");
    expect_parse_error("x.eds", line_of(text, "[1400sub100]", NULL), "[1400sub100]: a sub-index beyond 0xFF");
    edit_in(drive_text, NULL, "[1400]\n", "[1400Name]\nNrOfEntries=1\n\n[1400]\n");
    expect_parse_error("x.eds", line_of(text, "[1400Name]", NULL),
                       "[1400Name]: compact storage (CompactSubObj) is not supported");
    /* a sub-section without its object */
    edit_in(drive_text, NULL, "[6040]\n",
            "[6050sub1]\nParameterName=orphan\nDataType=0x0005\nAccessType=ro\n\n[6040]\n");
    expect_parse_error("x.eds", line_of(text, "[6050sub1]", NULL),
                       "[6050sub1]: a sub-section without its object (no [6050])");
    /* listed twice; in the wrong list */
    edit_in(drive_text, "[ManufacturerObjects]", "1=0x2100", "1=0x6060");
    expect_parse_error("x.eds", line_of(text, "[ManufacturerObjects]", "1="),
                       "[ManufacturerObjects] 1=0x6060: already "
                       "listed at line");
    edit_in(drive_text, "[ManufacturerObjects]", "1=0x2100", "1=0x6100");
    static char moved[sizeof text];
    snprintf(moved, sizeof moved, "%s", text);
    edit_in(moved, NULL, "[2100]", "[6100]");
    expect_parse_error("x.eds", line_of(text, "[ManufacturerObjects]", "1="),
                       "[ManufacturerObjects] 1=0x6100: belongs "
                       "in [OptionalObjects]");
    /* a huge line */
    static char name[3000];
    memset(name, 'n', sizeof name - 1);
    name[sizeof name - 1] = 0;
    char *big = malloc(sizeof name + 64);
    snprintf(big, sizeof name + 64, "ParameterName=%s", name);
    edit_in(drive_text, "[1017]", "ParameterName=Producer heartbeat time", big);
    free(big);
    expect_parse_error("x.eds", line_of(text, "[1017]", "ParameterName"), "a line longer than 1023 characters");
    /* a typo'd key, a key before any section, a value beyond its type, a default beyond its limit */
    edit_in(drive_text, "[1017]", "DefaultValue=100", "DefualtValue=100");
    expect_parse_error("x.eds", line_of(text, "[1017]", "DefualtValue"), "[1017] DefualtValue=100: unknown key");
    snprintf(text, sizeof text, "DataType=0x0007\n%s", drive_text);
    expect_parse_error("x.eds", 1, "DataType=0x0007: a key before the first [SECTION]");
    edit_in(drive_text, "[1017]", "DefaultValue=100", "DefaultValue=65536");
    expect_parse_error("x.eds", line_of(text, "[1017]", "DefaultValue"),
                       "[1017] DefaultValue=65536: is beyond the type's range (UNSIGNED16)");
    edit_in(drive_text, "[1019]", "DefaultValue=0", "DefaultValue=241");
    expect_parse_error("x.eds", line_of(text, "[1019]", "DefaultValue"), "[1019] DefaultValue=241: above HighLimit");
    edit_in(drive_text, "[1017]", "DefaultValue=100", "DefaultValue=$NODEID*2");
    expect_parse_error("x.eds", line_of(text, "[1017]", "DefaultValue"), "is not $NODEID+N or N+$NODEID");
    edit_in(drive_text, "[1017]", "ObjectType=0x7", "ObjectType=0x5");
    expect_parse_error("x.eds", line_of(text, "[1017]", "ObjectType"), "data type definitions");
    snprintf(text, sizeof text, "%s", drive_text);
    text[strstr(text, "[DeviceInfo]") - text] = '{';
    expect_parse_error("x.eds", line_of(text, "{DeviceInfo]", NULL), "{DeviceInfo]: neither [SECTION] nor KEY=VALUE");
    /* no [DeviceInfo] at all (and so its keys are a section's no more: drop it whole) */
    drop_section(drive_text, "[DeviceInfo]");
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), -1);
    assert_string_equal(err, "x.eds: no [DeviceInfo] section (CiA 306: every EDS has one)");
    /* a file too large, a NUL byte, a file that is not there */
    static char huge[CO_EDS_FILE_MAX + 2];
    memset(huge, ';', sizeof huge);
    assert_int_equal(co_eds_parse(&eds, "x.eds", huge, sizeof huge, err), -1);
    assert_string_equal(err, "x.eds: 1048578 bytes: larger than 1048576");
    snprintf(text, sizeof text, "%s", drive_text);
    text[strstr(text, "[1017]") - text + 2] = 0;
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(drive_text), err), -1);
    snprintf(want_nul, sizeof want_nul, "x.eds:%u: a NUL byte (not a text file)", line_of(drive_text, "[1017]", NULL));
    assert_string_equal(err, want_nul);
    assert_int_equal(co_eds_load(&eds, "config/eds/none.eds", err), -1);
    assert_string_equal(err, "config/eds/none.eds: cannot open: No such file or directory");
}

/* $NODEID+N and N+$NODEID, decimal, hexadecimal and octal, two's complement, and the range for the node. */
static void node_id_arithmetic(void **unused)
{
    edit_in(drive_text, "[1400sub1]", "DefaultValue=$NODEID+0x200", "DefaultValue=0x200 + $nodeid");
    static char t2[sizeof text];
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[1017]", "DefaultValue=100", "DefaultValue=0144"); /* octal: 100 */
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[1005]", "LowLimit=0x00000080", "LowLimit=128");
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[6071]", "LowLimit=-32000", "LowLimit=0x8300"); /* -32000 in 16-bit two's complement */
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), 0);
    int64_t v;
    assert_int_equal(co_eds_number(&eds, co_eds_find(&eds, 0x1400, 1), 1, &v, err), 1);
    assert_int_equal(v, 0x201);
    assert_int_equal(co_eds_number(&eds, co_eds_find(&eds, 0x1400, 1), 127, &v, err), 1);
    assert_int_equal(v, 0x27F);
    assert_int_equal(co_eds_number(&eds, co_eds_find(&eds, 0x1017, 0), 1, &v, err), 1);
    assert_int_equal(v, 100);
    co_node_config_t nc = drive_config(CO_402_MODE_CSV);
    co_node_init(&node, &nc, &node_tx);
    assert_int_equal(co_eds_check_od(&eds, &node.od, 1, err), 0); /* the same numbers as written in the file */
    co_eds_free(&eds);
    /* beyond UNSIGNED8 for node 127, not for node 1 */
    edit_in(drive_text, "[1400sub2]", "DefaultValue=1", "DefaultValue=$NODEID+129");
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), 0);
    uint64_t raw;
    if (co_eds_value(&eds, co_eds_find(&eds, 0x1400, 2), 1, &raw, err) != 1) fail_msg("%s", err);
    assert_int_equal(raw, 130);
    assert_int_equal(co_eds_value(&eds, co_eds_find(&eds, 0x1400, 2), 127, &raw, err), -1);
    char want[128];
    snprintf(want, sizeof want,
             "x.eds:%u: [1400sub2] DefaultValue=$NODEID+129: is beyond the type's range (UNSIGNED8, "
             "$NODEID 127)",
             line_of(text, "[1400sub2]", "DefaultValue"));
    assert_string_equal(err, want);
    co_eds_free(&eds);
    /* an empty number is none (python canopen reads it so), an empty string a value */
    edit_in(drive_text, "[1017]", "DefaultValue=100", "DefaultValue=");
    assert_int_equal(co_eds_parse(&eds, "x.eds", text, strlen(text), err), 0);
    assert_int_equal(co_eds_value(&eds, co_eds_find(&eds, 0x1017, 0), 1, &raw, err), 0);
    assert_string_equal(co_eds_value_text(co_eds_find(&eds, 0x2110, 0), NULL), "");
    co_eds_free(&eds);
}

/* --- the rig's glue: the master's check per node, rig-candrive's node from a DCF --------------- */

static can_rig_t rig;

static void make_rig(const char *drive_eds)
{
    memset(&rig, 0, sizeof rig);
    rig.bitrate = 1000000;
    rig.boot_timeout_ms = rig.sdo_timeout_ms = rig.transition_timeout_ms = rig.tpdo_timeout_ms = 100;
    rig.heartbeat_ms = 100;
    rig.heartbeat_timeout_ms = 300;
    rig.rpdo_timeout_ms = 20;
    rig.num_joints = 1;
    snprintf(rig.joint[0].name, sizeof rig.joint[0].name, "R1");
    rig.joint[0].node = 1;
    rig.joint[0].mode = CO_402_MODE_CSV;
    snprintf(rig.joint[0].eds, sizeof rig.joint[0].eds, "%s", drive_eds);
    rig.num_gauges = 4;
    rig.gauge_node = 10;
    snprintf(rig.gauge_eds, sizeof rig.gauge_eds, "%s", GAUGES_EDS);
}

static void rig_checks(void **unused)
{
    make_rig(DRIVE_EDS);
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), 0);
    rig.sync_overflow = 240; /* lockstep: 0x1019 and 0x2100 too */
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), 0);
    /* a DCF of another node, and of another bus */
    edit_in(drive_text, NULL, "[DeviceInfo]", "[DeviceComissioning]\nNodeID=2\nBaudrate=500\n\n[DeviceInfo]");
    const char *path = write_file("other.dcf", text);
    make_rig(path);
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), -1);
    char want[3 * ERR_LEN];
    snprintf(want, sizeof want, "can.joint.R1.eds: %s:%u: [DeviceComissioning] NodeID=2: the rig's node is 1", path,
             line_of(text, "[DeviceComissioning]", "NodeID"));
    assert_string_equal(err, want);
    edit_in(drive_text, NULL, "[DeviceInfo]", "[DeviceComissioning]\nNodeID=1\nBaudrate=500\n\n[DeviceInfo]");
    path = write_file("bus.dcf", text);
    make_rig(path);
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), -1);
    assert_non_null(strstr(err, "[DeviceComissioning] Baudrate=500: node 1: the rig's bus runs at 1000 kbit/s"));
    /* a device that does not run at the rig's bit rate */
    edit_in(drive_text, "[DeviceInfo]", "BaudRate_1000=1", "BaudRate_1000=0");
    path = write_file("slow.eds", text);
    make_rig(path);
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), -1);
    snprintf(want, sizeof want,
             "can.joint.R1.eds: %s:%u: [DeviceInfo] BaudRate_1000: node 1: not supported (not 1), and the rig's bus "
             "runs at 1000 kbit/s",
             path, line_of(text, "[DeviceInfo]", NULL));
    assert_string_equal(err, want);
    /* a gauge node with a fifth gauge: the amplifier's file has four */
    make_rig(DRIVE_EDS);
    rig.num_gauges = 5;
    can_bus_master_init(&master, &rig, 1000, "test", &master_tx);
    assert_int_equal(can_bus_check_eds(&master, &rig, err), -1);
    snprintf(want, sizeof want,
             "can.gauges.eds: %s:%u: [OptionalObjects]: node 10: 0x1801:1 (TPDO communication "
             "parameter): not in the EDS: the master writes it by SDO (0x8000028A)",
             GAUGES_EDS, line_of(gauges_text, "[OptionalObjects]", NULL));
    assert_string_equal(err, want);
}

/* rig-candrive's node from a DCF: its ParameterValues are the node's values after reset
 * communication as well as at start (co_node brings back its configuration on a reset). */
static void candrive_node_from_dcf(void **unused)
{
    edit_in(drive_text, "[1017]", "DefaultValue=100", "DefaultValue=100\nParameterValue=50");
    static char t2[sizeof text];
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[1006]", "DefaultValue=0", "DefaultValue=0\nParameterValue=2000");
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[6060]", "DefaultValue=9", "DefaultValue=10"); /* boots in CST: its mapping too */
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[1600sub2]", "DefaultValue=0x60FF0020", "DefaultValue=0x60710010");
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[6061]", "DefaultValue=9", "DefaultValue=10");
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[1400sub5]", "DefaultValue=0", "DefaultValue=0\nParameterValue=25");
    const char *path = write_file("drive.dcf", text);
    co_node_config_t nc = { .id = 1,
                            .mode = CO_402_MODE_CSV,
                            .heartbeat_ms = 100,
                            .sync_period_us = 1000,
                            .rpdo_timeout_ms = 20,
                            .torque_limit = 32000,
                            .velocity_limit = 1 << 30,
                            .sync_clock_index = 0x2100 };
    int rc = can_bus_node_from_eds(&nc, path, "--eds", err);
    if (rc) fail_msg("%s", err);
    assert_int_equal(nc.heartbeat_ms, 50);
    assert_int_equal(nc.sync_period_us, 2000);
    assert_int_equal(nc.rpdo_timeout_ms, 25);
    assert_int_equal(nc.mode, CO_402_MODE_CST);
    co_node_init(&node, &nc, &node_tx);
    assert_int_equal(node.hb.period_ms, 50);
    assert_int_equal(node.rpdo.map[1], 0x60710010u);
    /* the master writes 0x1017 := 200, then resets the node's communication: back to 50 */
    node.hb.period_ms = 200;
    node.rpdo.event_timer_ms = 7;
    struct can_frame reset = { .can_id = 0x000, .len = 2, .data = { 0x82, 1 } };
    co_node_receive(&node, &reset);
    assert_int_equal(node.hb.period_ms, 50);
    assert_int_equal(node.rpdo.event_timer_ms, 25);
    /* a DCF the node cannot be: a transmission type co_node does not reset to */
    edit_in(drive_text, "[1800sub2]", "DefaultValue=1", "DefaultValue=1\nParameterValue=254");
    path = write_file("async.dcf", text);
    nc = drive_config(CO_402_MODE_CSV);
    assert_int_equal(can_bus_node_from_eds(&nc, path, "can.joint.R1.eds", err), -1);
    char want[3 * ERR_LEN];
    snprintf(want, sizeof want,
             "can.joint.R1.eds: %s:%u: [1800sub2] ParameterValue=254: node 1: 0x1800:2 (TPDO1 communication "
             "parameter / Transmission type): the node's dictionary holds 1 (0x1)",
             path, line_of(text, "[1800sub2]", "ParameterValue"));
    assert_string_equal(err, want);
    /* an object the EDS has and the node not; a drive mode co_node does not run */
    edit_in(drive_text, "[ManufacturerObjects]", "SupportedObjects=2\n1=0x2100\n2=0x2110\n",
            "SupportedObjects=3\n1=0x2100\n2=0x2110\n3=0x2101\n\n[2101]\nParameterName=extra\nDataType=0x0005\n"
            "AccessType=rw\n"
            "DefaultValue=0\n");
    path = write_file("extra.eds", text);
    nc = drive_config(CO_402_MODE_CSV);
    assert_int_equal(can_bus_node_from_eds(&nc, path, "--eds", err), -1);
    assert_non_null(strstr(err, "[2101]: node 1: 0x2101:0 (extra): in the EDS, not in the node's dictionary"));
    edit_in(drive_text, "[6060]", "DefaultValue=9", "DefaultValue=1");
    snprintf(t2, sizeof t2, "%s", text);
    edit_in(t2, "[6060]", "LowLimit=8", "LowLimit=1");
    path = write_file("pp.eds", text);
    nc = drive_config(CO_402_MODE_CSV);
    assert_int_equal(can_bus_node_from_eds(&nc, path, "--eds", err), -1);
    assert_non_null(
        strstr(err, "[6060] DefaultValue=1: node 1: rig-candrive's drive runs CSP (8), CSV (9) or CST (10)"));
    /* without 0x2100 the node has no SYNC clock object (and the lockstep master's check refuses it) */
    edit_in(drive_text, NULL, "[ManufacturerObjects]\nSupportedObjects=2\n1=0x2100\n2=0x2110\n",
            "[ManufacturerObjects]\nSupportedObjects=1\n1=0x2110\n");
    static char none[sizeof text];
    snprintf(none, sizeof none, "%s", text);
    drop_section(none, "[2100]");
    path = write_file("nolockstep.eds", text);
    nc = drive_config(CO_402_MODE_CSV);
    rc = can_bus_node_from_eds(&nc, path, "--eds", err);
    if (rc) fail_msg("%s", err);
    assert_int_equal(nc.sync_clock_index, 0);
}

/* Damaged files (bytes flipped, lines cut, a cut at a random place, a NUL) never crash the reader:
 * each read is accepted or refused with one line that names the file. */
static void random_damage(void **unused)
{
    static char damaged[sizeof drive_text];
    size_t len = strlen(drive_text);
    unsigned refused = 0;
    for (int i = 0; i < 3000; i++) {
        memcpy(damaged, drive_text, len + 1);
        size_t n = len;
        int edits = 1 + (int)uniform(0, 4);
        for (int e = 0; e < edits; e++) {
            size_t at = (size_t)uniform(0, (double)n);
            switch ((int)uniform(0, 4)) {
            case 0: damaged[at] = (char)(int)uniform(0, 256); break;              /* any byte */
            case 1: damaged[at] = "[]=;\n $x0"[(int)uniform(0, 10)]; break;       /* a syntax byte */
            case 2: n = at; break;                                                /* cut short */
            default: memmove(damaged + at, damaged + at + 1, n - at), n--; break; /* a byte dropped */
            }
        }
        int rc = co_eds_parse(&eds, "d.eds", damaged, n, err);
        if (rc == 0) {
            co_eds_free(&eds);
            continue;
        }
        refused++;
        assert_int_equal(rc, -1);
        assert_null(strchr(err, '\n'));
        assert_int_equal(strncmp(err, "d.eds", 5), 0);
        assert_null(eds.text); /* nothing left allocated */
    }
    print_message("# %u of 3000 damaged copies refused\n", refused);
    assert_true(refused > 1000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shipped_files_read),
        cmocka_unit_test(shipped_files_are_the_nodes_dictionaries),
        cmocka_unit_test(master_uses_pass_the_shipped_files),
        cmocka_unit_test(master_use_errors),
        cmocka_unit_test(parse_errors),
        cmocka_unit_test(node_id_arithmetic),
        cmocka_unit_test(rig_checks),
        cmocka_unit_test(candrive_node_from_dcf),
        cmocka_unit_test(random_damage),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
