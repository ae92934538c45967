/* rig-eds: reads a CiA 306 EDS or DCF as the CAN backend and rig-candrive read it (lib/canopen/co_eds.h)
 * and says what is wrong with it (one line naming file:line, the section and the key; exit 2), or
 * lists its entries, one a line, tab-separated (exit 0):
 *   INDEX SUB OBJECT_TYPE DATA_TYPE ACCESS PDO_MAPPING VALUE LOW HIGH NAME
 * as 0x1018 1 0x7 0x0007 ro 0 42 - - Vendor-ID: the value is the device's (DCF: ParameterValue,
 * else DefaultValue) with $NODEID = --node (default: the DCF's NodeID, else 1), integers in decimal,
 * bytes in lower-case hexadecimal, text as written; "-" when not given. An ARRAY or RECORD's own
 * section is a line of sub 0 with DATA_TYPE, ACCESS and the rest "-" before its sub-sections'.
 *   rig-eds [--node N] FILE...
 * tests/integration/eds_python.py compares the listing with the python canopen package's reading. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "canopen/co_eds.h"

static void number(const co_eds_t *eds, const co_eds_object_t *o, co_eds_key_t k, int node, char *out, size_t len)
{
    const char *text = o->value[k];
    if (!text) {
        snprintf(out, len, "-");
        return;
    }
    if (!co_eds_type_integer(o->data_type)) {
        if (o->data_type == CO_DT_OCTET_STRING || o->data_type == CO_DT_DOMAIN) {
            size_t n = 0;
            for (const char *c = text; *c && n + 1 < len; c++)
                if (*c != ' ') out[n++] = (char)(*c >= 'A' && *c <= 'F' ? *c - 'A' + 'a' : *c);
            out[n] = 0;
        } else snprintf(out, len, "%s", text);
        return;
    }
    int64_t v;
    char err[ERR_LEN];
    if (co_eds_key_number(eds, o, k, node, &v, err) == 1) {
        if (o->data_type == CO_DT_UNSIGNED64) snprintf(out, len, "%llu", (unsigned long long)v);
        else snprintf(out, len, "%lld", (long long)v);
    } else snprintf(out, len, "?");
}

static int list(const char *path, int node)
{
    co_eds_t eds;
    char err[ERR_LEN];
    if (co_eds_load(&eds, path, err)) {
        fprintf(stderr, "rig-eds: %s\n", err);
        return 2;
    }
    if (!node) node = eds.node_id ? eds.node_id : 1;
    for (unsigned i = 0; i < eds.count; i++) {
        const co_eds_object_t *o = &eds.object[i];
        if (o->object_type == CO_EDS_ARRAY || o->object_type == CO_EDS_RECORD) {
            printf("0x%04X\t-\t0x%X\t-\t-\t-\t-\t-\t-\t%s\n", o->index, o->object_type, o->value[CO_EDS_KEY_NAME]);
            continue;
        }
        char value[300], low[40], high[40];
        co_eds_key_t k;
        co_eds_value_text(o, &k);
        number(&eds, o, k, node, value, sizeof value);
        number(&eds, o, CO_EDS_KEY_LOW, node, low, sizeof low);
        number(&eds, o, CO_EDS_KEY_HIGH, node, high, sizeof high);
        printf("0x%04X\t%u\t0x%X\t0x%04X\t%s\t%d\t%s\t%s\t%s\t%s\n", o->index, o->subindex, o->object_type,
               o->data_type, co_eds_access_name(o->access), o->pdo_mapping, value, low, high,
               o->value[CO_EDS_KEY_NAME]);
    }
    co_eds_free(&eds);
    return 0;
}

int main(int argc, char **argv)
{
    int node = 0, rc = 0, files = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--node") && i + 1 < argc) {
            char *end;
            long n = strtol(argv[++i], &end, 0);
            if (*end || n < 1 || n > 127) {
                fprintf(stderr, "rig-eds: --node %s: expected a node-ID 1 .. 127\n", argv[i]);
                return 2;
            }
            node = (int)n;
        } else if (!strcmp(argv[i], "--help") || argv[i][0] == '-') {
            fprintf(argv[i][2] == 'h' ? stdout : stderr,
                    "usage: rig-eds [--node N] FILE...\n"
                    "Reads CiA 306 EDS/DCF files as rig-plant --backend can and rig-candrive do: the first error\n"
                    "(file:line, section, key) and exit 2, or the entries one a line, tab-separated:\n"
                    "INDEX SUB OBJECT_TYPE DATA_TYPE ACCESS PDO_MAPPING VALUE LOW HIGH NAME ($NODEID = N,\n"
                    "default the DCF's NodeID, else 1).\n");
            return strcmp(argv[i], "--help") ? 2 : 0;
        } else {
            files++;
            int r = list(argv[i], node);
            if (r > rc) rc = r;
        }
    }
    if (!files) {
        fprintf(stderr, "rig-eds: no FILE (see --help)\n");
        return 2;
    }
    return rc;
}
