/* co_eds.c - CiA 306 EDS/DCF: the INI lines, the sections' meaning, the lists' cross-checks, the
 * values by data type, and the check of a master's uses. */
#include "canopen/co_eds.h"
#include "canopen/co_frame.h"

#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

enum { LIST_MANDATORY, LIST_OPTIONAL, LIST_MANUFACTURER, LISTS };
static const char *const list_names[LISTS] = { "MandatoryObjects", "OptionalObjects", "ManufacturerObjects" };

/* Other sections read for a few keys, or only for their place. */
enum { SEC_NONE, SEC_OBJECT, SEC_LIST, SEC_FILE_INFO, SEC_DEVICE_INFO, SEC_COMMISSIONING, SEC_OTHER };

typedef struct {
    uint16_t index;
    uint16_t number; /* N of N=0xINDEX */
    unsigned line;
    uint8_t list;
} list_entry_t;

/* The parse in progress. */
typedef struct {
    co_eds_t *eds;
    char *err;
    unsigned line;
    int kind; /* SEC_* of the section being read */
    const char *section;
    unsigned section_line;
    co_eds_object_t *obj;  /* SEC_OBJECT */
    unsigned ignored_seen; /* bits: the keys accepted and not used (ObjFlags ...) given so far */
    /* SEC_LIST */
    int list;
    long supported;          /* SupportedObjects, -1 not given */
    unsigned supported_line; /* its line */
    unsigned given;          /* entries 1..N given */
    list_entry_t *entry;
    unsigned num_entries, max_entries;
    const char **names; /* the sections seen, for the duplicates */
    unsigned *name_lines;
    unsigned num_names, max_sections;
    unsigned baud_seen, comm_seen;
} parse_t;

static const char *const key_names[CO_EDS_KEYS] = { "ParameterName", "ObjectType",     "DataType",   "AccessType",
                                                    "DefaultValue",  "ParameterValue", "PDOMapping", "SubNumber",
                                                    "LowLimit",      "HighLimit" };
/* CiA 306 keys accepted and not used (and python canopen's StorageLocation, Factor, Description, Unit). */
static const char *const ignored_keys[] = { "ObjFlags",        "Denotation", "UploadFile",  "DownloadFile",
                                            "StorageLocation", "Factor",     "Description", "Unit" };
#define NUM_IGNORED (sizeof ignored_keys / sizeof ignored_keys[0])

const char *co_eds_key_name(co_eds_key_t k) { return k < CO_EDS_KEYS ? key_names[k] : "?"; }

static const char *const access_names[] = { "ro", "wo", "rw", "rwr", "rww", "const" };
const char *co_eds_access_name(co_eds_access_t a) { return a <= CO_EDS_CONST ? access_names[a] : "?"; }
bool co_eds_readable(co_eds_access_t a) { return a != CO_EDS_WO; }
bool co_eds_writable(co_eds_access_t a)
{
    return a == CO_EDS_WO || a == CO_EDS_RW || a == CO_EDS_RWR || a == CO_EDS_RWW;
}

/* --- data types ----------------------------------------------------------------------------- */

typedef struct {
    uint16_t type;
    const char *name;
    uint8_t size; /* 0: any length */
    bool is_signed, integer;
} type_info_t;

static const type_info_t types[] = {
    { CO_DT_BOOLEAN, "BOOLEAN", 1, false, true },
    { CO_DT_INTEGER8, "INTEGER8", 1, true, true },
    { CO_DT_INTEGER16, "INTEGER16", 2, true, true },
    { CO_DT_INTEGER32, "INTEGER32", 4, true, true },
    { CO_DT_UNSIGNED8, "UNSIGNED8", 1, false, true },
    { CO_DT_UNSIGNED16, "UNSIGNED16", 2, false, true },
    { CO_DT_UNSIGNED32, "UNSIGNED32", 4, false, true },
    { CO_DT_REAL32, "REAL32", 4, false, false },
    { CO_DT_VISIBLE_STRING, "VISIBLE_STRING", 0, false, false },
    { CO_DT_OCTET_STRING, "OCTET_STRING", 0, false, false },
    { CO_DT_UNICODE_STRING, "UNICODE_STRING", 0, false, false },
    { CO_DT_TIME_OF_DAY, "TIME_OF_DAY", 6, false, true },
    { CO_DT_TIME_DIFFERENCE, "TIME_DIFFERENCE", 6, false, true },
    { CO_DT_DOMAIN, "DOMAIN", 0, false, false },
    { CO_DT_INTEGER24, "INTEGER24", 3, true, true },
    { CO_DT_REAL64, "REAL64", 8, false, false },
    { CO_DT_INTEGER40, "INTEGER40", 5, true, true },
    { CO_DT_INTEGER48, "INTEGER48", 6, true, true },
    { CO_DT_INTEGER56, "INTEGER56", 7, true, true },
    { CO_DT_INTEGER64, "INTEGER64", 8, true, true },
    { CO_DT_UNSIGNED24, "UNSIGNED24", 3, false, true },
    { CO_DT_UNSIGNED40, "UNSIGNED40", 5, false, true },
    { CO_DT_UNSIGNED48, "UNSIGNED48", 6, false, true },
    { CO_DT_UNSIGNED56, "UNSIGNED56", 7, false, true },
    { CO_DT_UNSIGNED64, "UNSIGNED64", 8, false, true },
};

static const type_info_t *type_info(uint16_t t)
{
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (types[i].type == t) return &types[i];
    return NULL;
}

unsigned co_eds_type_size(uint16_t t) { return type_info(t) ? type_info(t)->size : 0; }
bool co_eds_type_signed(uint16_t t) { return type_info(t) && type_info(t)->is_signed; }
bool co_eds_type_integer(uint16_t t) { return type_info(t) && type_info(t)->integer; }
const char *co_eds_type_name(uint16_t t) { return type_info(t) ? type_info(t)->name : NULL; }

/* --- values --------------------------------------------------------------------------------- */

/* An unsigned literal: 0x hexadecimal, a leading 0 octal, else decimal (CiA 306). */
static bool literal(const char *s, size_t n, uint64_t *v, bool *hex)
{
    char buf[32];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, s, n);
    buf[n] = 0;
    int base = 10;
    const char *digits = buf;
    *hex = false;
    if (n > 2 && buf[0] == '0' && (buf[1] == 'x' || buf[1] == 'X')) {
        base = 16;
        digits = buf + 2;
        *hex = true;
    } else if (n > 1 && buf[0] == '0') {
        base = 8;
        digits = buf + 1;
    }
    for (const char *c = digits; *c; c++)
        if (!(base == 16 ? isxdigit((unsigned char)*c) : *c >= '0' && *c < (base == 8 ? '8' : ':'))) return false;
    char *end;
    errno = 0;
    *v = strtoull(digits, &end, base);
    return !*end && errno != ERANGE;
}

/* TEXT as an integer of type T with $NODEID = NODE: its raw bits (two's complement, masked to the
 * type's size). NULL, or why not. */
static const char *parse_integer(const char *text, uint16_t t, int node, uint64_t *raw)
{
    const type_info_t *ti = type_info(t);
    unsigned bits = 8u * ti->size;
    uint64_t max = bits == 64 ? UINT64_MAX : (1ull << bits) - 1, mag = 0;
    bool neg = false, hex = false, relative = false;
    char s[64];
    size_t n = 0;
    for (const char *c = text; *c; c++) /* without blanks, as python canopen reads it */
        if (*c != ' ' && *c != '\t') {
            if (n + 1 >= sizeof s) return "is too long for an integer";
            s[n++] = *c;
        }
    s[n] = 0;
    if (!n) return "is empty";
    /* one literal, or $NODEID with one literal before or after a '+' */
    char *at = strcasestr(s, "$NODEID");
    if (at) {
        relative = true;
        char *rest = at + 7;
        if (at == s && !*rest) mag = 0;
        else if (at == s && *rest == '+') {
            if (!literal(rest + 1, strlen(rest + 1), &mag, &hex)) return "is not $NODEID+N (N an integer)";
        } else if (!*rest && at > s && at[-1] == '+') {
            if (!literal(s, (size_t)(at - 1 - s), &mag, &hex)) return "is not N+$NODEID (N an integer)";
        } else {
            return "is not $NODEID+N or N+$NODEID";
        }
        if (mag > UINT64_MAX - (uint64_t)node) return "is beyond the type's range";
        mag += (uint64_t)node;
    } else {
        const char *d = s;
        if (*d == '-') neg = true, d++;
        if (!literal(d, strlen(d), &mag, &hex)) return "is not an integer (decimal, 0x hexadecimal, 0 octal)";
    }
    if (t == CO_DT_BOOLEAN) {
        if (neg || mag > 1) return "is not a BOOLEAN (0 or 1)";
        *raw = mag;
        return NULL;
    }
    if (!ti->is_signed) {
        if ((neg && mag) || mag > max) return "is beyond the type's range";
        *raw = mag;
        return NULL;
    }
    uint64_t half = 1ull << (bits - 1);
    if (neg) {
        if (mag > half) return "is beyond the type's range";
        *raw = (0 - mag) & max;
    } else if (hex && !relative && mag <= max) { /* a bit pattern: two's complement */
        *raw = mag;
    } else {
        if (mag >= half) return "is beyond the type's range";
        *raw = mag;
    }
    return NULL;
}

static int64_t sign_extend(uint64_t raw, unsigned size)
{
    if (size >= 8) return (int64_t)raw;
    uint64_t sign = 1ull << (8 * size - 1);
    return (int64_t)((raw ^ sign) - sign);
}

/* The value's syntax for its type (integers with $NODEID = NODE). NULL, or why not. */
static const char *check_value(const char *text, uint16_t t, int node)
{
    if (co_eds_type_integer(t)) {
        uint64_t raw;
        return parse_integer(text, t, node, &raw);
    }
    if (t == CO_DT_REAL32 || t == CO_DT_REAL64) {
        char *end;
        strtod(text, &end);
        return end == text || *end ? "is not a real number" : NULL;
    }
    if (t == CO_DT_OCTET_STRING || t == CO_DT_DOMAIN) { /* bytes in hexadecimal, blanks between */
        unsigned digits = 0;
        for (const char *c = text; *c; c++) {
            if (*c == ' ' && digits % 2 == 0) continue;
            if (!isxdigit((unsigned char)*c)) return "is not bytes in hexadecimal (\"01 ab ...\")";
            digits++;
        }
        return digits % 2 ? "is not bytes in hexadecimal: an odd number of digits" : NULL;
    }
    return NULL; /* strings: any text */
}

const char *co_eds_value_text(const co_eds_object_t *o, co_eds_key_t *key)
{
    co_eds_key_t k = o->value[CO_EDS_KEY_PARAMETER] ? CO_EDS_KEY_PARAMETER : CO_EDS_KEY_DEFAULT;
    if (key) *key = k;
    return o->value[k];
}

static int fail(char *err, const co_eds_t *eds, unsigned line, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail(char *err, const co_eds_t *eds, unsigned line, const char *fmt, ...)
{
    char what[ERR_LEN];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (line) return err_set(err, "%s:%u: %s", eds->path, line, what);
    return err_set(err, "%s: %s", eds->path, what);
}

int co_eds_key_raw(const co_eds_t *eds, const co_eds_object_t *o, co_eds_key_t k, int node_id, uint64_t *raw,
                   char err[ERR_LEN])
{
    const char *text = k < CO_EDS_KEYS ? o->value[k] : NULL;
    if (!text || !co_eds_type_integer(o->data_type)) return 0;
    const char *why = parse_integer(text, o->data_type, node_id, raw);
    if (why)
        return fail(err, eds, o->key_line[k], "[%s] %s=%s: %s (%s, $NODEID %d)", o->section, key_names[k], text, why,
                    co_eds_type_name(o->data_type), node_id);
    return 1;
}

int co_eds_key_number(const co_eds_t *eds, const co_eds_object_t *o, co_eds_key_t k, int node_id, int64_t *number,
                      char err[ERR_LEN])
{
    uint64_t raw;
    int rc = co_eds_key_raw(eds, o, k, node_id, &raw, err);
    if (rc == 1)
        *number = co_eds_type_signed(o->data_type) ? sign_extend(raw, co_eds_type_size(o->data_type)) : (int64_t)raw;
    return rc;
}

int co_eds_value(const co_eds_t *eds, const co_eds_object_t *o, int node_id, uint64_t *raw, char err[ERR_LEN])
{
    co_eds_key_t k;
    co_eds_value_text(o, &k);
    return co_eds_key_raw(eds, o, k, node_id, raw, err);
}

int co_eds_number(const co_eds_t *eds, const co_eds_object_t *o, int node_id, int64_t *number, char err[ERR_LEN])
{
    co_eds_key_t k;
    co_eds_value_text(o, &k);
    return co_eds_key_number(eds, o, k, node_id, number, err);
}

/* --- lookup --------------------------------------------------------------------------------- */

const co_eds_object_t *co_eds_find_object(const co_eds_t *eds, uint16_t index)
{
    for (unsigned i = 0; i < eds->count; i++)
        if (!eds->object[i].sub && eds->object[i].index == index) return &eds->object[i];
    return NULL;
}

const co_eds_object_t *co_eds_find(const co_eds_t *eds, uint16_t index, uint8_t subindex)
{
    const co_eds_object_t *o = co_eds_find_object(eds, index);
    if (!o) return NULL;
    if (o->object_type == CO_EDS_VAR || o->object_type == CO_EDS_DOMAIN) return subindex == 0 ? o : NULL;
    for (unsigned i = 0; i < eds->count; i++)
        if (eds->object[i].sub && eds->object[i].index == index && eds->object[i].subindex == subindex)
            return &eds->object[i];
    return NULL;
}

/* --- one object section, once all its keys are read ------------------------------------------ */

/* An integer key's value (ObjectType, DataType, SubNumber, PDOMapping): any of CiA 306's forms. */
static bool key_number(const co_eds_object_t *o, co_eds_key_t k, uint64_t *v)
{
    uint64_t raw;
    if (parse_integer(o->value[k], CO_DT_UNSIGNED32, 0, &raw) || strcasestr(o->value[k], "$NODEID")) return false;
    *v = raw;
    return true;
}

static int key_fail(parse_t *p, const co_eds_object_t *o, co_eds_key_t k, const char *why)
{
    return fail(p->err, p->eds, o->key_line[k], "[%s] %s=%s: %s", o->section, key_names[k], o->value[k], why);
}

static int finish_object(parse_t *p, co_eds_object_t *o)
{
    uint64_t v;
    if (!o->value[CO_EDS_KEY_NAME])
        return fail(p->err, p->eds, o->line, "[%s]: no ParameterName (every object needs one)", o->section);
    o->object_type = CO_EDS_VAR; /* CiA 306 4.6.3.2: VAR when not given */
    if (o->value[CO_EDS_KEY_OBJECT_TYPE]) {
        if (!key_number(o, CO_EDS_KEY_OBJECT_TYPE, &v)) return key_fail(p, o, CO_EDS_KEY_OBJECT_TYPE, "not a number");
        if (v == 0x5 || v == 0x6)
            return key_fail(p, o, CO_EDS_KEY_OBJECT_TYPE,
                            "data type definitions (DEFTYPE, DEFSTRUCT) are not supported");
        if (v != CO_EDS_DOMAIN && v != CO_EDS_VAR && v != CO_EDS_ARRAY && v != CO_EDS_RECORD)
            return key_fail(p, o, CO_EDS_KEY_OBJECT_TYPE,
                            "not an object type (0x2 DOMAIN, 0x7 VAR, 0x8 ARRAY, 0x9 RECORD)");
        o->object_type = (uint8_t)v;
    }
    bool compound = o->object_type == CO_EDS_ARRAY || o->object_type == CO_EDS_RECORD;
    if (o->sub && compound) return key_fail(p, o, CO_EDS_KEY_OBJECT_TYPE, "a sub-section is a VAR (0x7)");
    if (compound) {
        if (!o->value[CO_EDS_KEY_SUB_NUMBER])
            return fail(p->err, p->eds, o->line, "[%s] ObjectType=%s: no SubNumber (an ARRAY or RECORD needs one)",
                        o->section, o->value[CO_EDS_KEY_OBJECT_TYPE]);
        if (!key_number(o, CO_EDS_KEY_SUB_NUMBER, &v) || v < 1 || v > 255)
            return key_fail(p, o, CO_EDS_KEY_SUB_NUMBER, "not a number of sub-indices (1 .. 255)");
        o->sub_number = (uint8_t)v;
        for (co_eds_key_t k = CO_EDS_KEY_DATA_TYPE; k < CO_EDS_KEYS; k++)
            if (k != CO_EDS_KEY_SUB_NUMBER && o->value[k])
                return key_fail(p, o, k, "belongs to the sub-sections of an ARRAY or RECORD");
        return 0;
    }
    if (o->value[CO_EDS_KEY_SUB_NUMBER]) return key_fail(p, o, CO_EDS_KEY_SUB_NUMBER, "a VAR has no sub-indices");
    if (!o->value[CO_EDS_KEY_DATA_TYPE])
        return fail(p->err, p->eds, o->line, "[%s]: no DataType (a VAR needs one)", o->section);
    if (!key_number(o, CO_EDS_KEY_DATA_TYPE, &v) || !type_info((uint16_t)v) || v > 0xFFFF)
        return key_fail(p, o, CO_EDS_KEY_DATA_TYPE,
                        "not a data type of CiA 301 (0x0001 BOOLEAN .. 0x0007 UNSIGNED32, 0x0009 VISIBLE_STRING, "
                        "0x000F DOMAIN .. 0x001B UNSIGNED64)");
    o->data_type = (uint16_t)v;
    if (!o->value[CO_EDS_KEY_ACCESS])
        return fail(p->err, p->eds, o->line, "[%s]: no AccessType (a VAR needs one)", o->section);
    unsigned a = 0;
    while (a <= CO_EDS_CONST && strcasecmp(o->value[CO_EDS_KEY_ACCESS], access_names[a])) a++;
    if (a > CO_EDS_CONST) return key_fail(p, o, CO_EDS_KEY_ACCESS, "not an access type (ro, wo, rw, rwr, rww, const)");
    o->access = (co_eds_access_t)a;
    if (o->value[CO_EDS_KEY_PDO]) {
        if (!key_number(o, CO_EDS_KEY_PDO, &v) || v > 1) return key_fail(p, o, CO_EDS_KEY_PDO, "not 0 or 1");
        o->pdo_mapping = v == 1;
    }
    /* the values: their syntax and range for the type (with $NODEID 1), within the limits; an empty
     * number is none (python canopen reads it so) */
    int node = p->eds->node_id ? p->eds->node_id : 1;
    bool bytes = o->data_type == CO_DT_VISIBLE_STRING || o->data_type == CO_DT_OCTET_STRING ||
                 o->data_type == CO_DT_UNICODE_STRING || o->data_type == CO_DT_DOMAIN;
    for (co_eds_key_t k = CO_EDS_KEY_DEFAULT; k < CO_EDS_KEYS && !bytes; k++)
        if (o->value[k] && !o->value[k][0] && k != CO_EDS_KEY_PDO && k != CO_EDS_KEY_SUB_NUMBER) o->value[k] = NULL;
    for (co_eds_key_t k = CO_EDS_KEY_DEFAULT; k < CO_EDS_KEYS; k++) {
        if (!o->value[k] || k == CO_EDS_KEY_PDO || k == CO_EDS_KEY_SUB_NUMBER) continue;
        bool limit = k == CO_EDS_KEY_LOW || k == CO_EDS_KEY_HIGH;
        if (limit && !co_eds_type_integer(o->data_type) && o->data_type != CO_DT_REAL32 && o->data_type != CO_DT_REAL64)
            return key_fail(p, o, k, "a limit of a type that is not a number");
        const char *why = check_value(o->value[k], o->data_type, node);
        if (why) {
            char text[ERR_LEN];
            snprintf(text, sizeof text, "%s (%s)", why, co_eds_type_name(o->data_type));
            return key_fail(p, o, k, text);
        }
    }
    if (!co_eds_type_integer(o->data_type)) return 0;
    int64_t number[CO_EDS_KEYS];
    uint64_t raw;
    for (co_eds_key_t k = CO_EDS_KEY_DEFAULT; k < CO_EDS_KEYS; k++) {
        if (!o->value[k] || k == CO_EDS_KEY_PDO || k == CO_EDS_KEY_SUB_NUMBER) continue;
        parse_integer(o->value[k], o->data_type, node, &raw);
        number[k] = co_eds_type_signed(o->data_type) ? sign_extend(raw, co_eds_type_size(o->data_type)) : (int64_t)raw;
    }
    bool unsigned64 = o->data_type == CO_DT_UNSIGNED64; /* compared as unsigned */
#define BELOW(a, b) (unsigned64 ? (uint64_t)(a) < (uint64_t)(b) : (a) < (b))
    if (o->value[CO_EDS_KEY_LOW] && o->value[CO_EDS_KEY_HIGH] && BELOW(number[CO_EDS_KEY_HIGH], number[CO_EDS_KEY_LOW]))
        return key_fail(p, o, CO_EDS_KEY_HIGH, "below LowLimit");
    for (co_eds_key_t k = CO_EDS_KEY_DEFAULT; k <= CO_EDS_KEY_PARAMETER; k++) {
        if (!o->value[k]) continue;
        if (o->value[CO_EDS_KEY_LOW] && BELOW(number[k], number[CO_EDS_KEY_LOW]))
            return key_fail(p, o, k, "below LowLimit");
        if (o->value[CO_EDS_KEY_HIGH] && BELOW(number[CO_EDS_KEY_HIGH], number[k]))
            return key_fail(p, o, k, "above HighLimit");
    }
#undef BELOW
    return 0;
}

/* --- sections ------------------------------------------------------------------------------- */

static bool all_hex(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isxdigit((unsigned char)s[i])) return false;
    return n > 0;
}

/* The end of the section being read (a new header, or the end of the file). */
static int end_section(parse_t *p)
{
    if (p->kind == SEC_OBJECT) return finish_object(p, p->obj);
    if (p->kind != SEC_LIST) return 0;
    const char *name = list_names[p->list];
    if (p->supported < 0)
        return fail(p->err, p->eds, p->section_line, "[%s]: no SupportedObjects (the count of the list)", name);
    if ((long)p->given != p->supported) {
        return fail(p->err, p->eds, p->supported_line,
                    "[%s] SupportedObjects=%ld: %u entries given (1 .. %ld expected)", name, p->supported, p->given,
                    p->supported);
    }
    return 0;
}

static int begin_section(parse_t *p, char *name)
{
    if (end_section(p)) return -1;
    co_eds_t *eds = p->eds;
    size_t n = strlen(name);
    p->section = name;
    p->section_line = p->line;
    p->ignored_seen = 0;
    if (n >= 4 && all_hex(name, 4)) {
        uint16_t index = (uint16_t)strtoul((char[5]){ name[0], name[1], name[2], name[3], 0 }, NULL, 16);
        bool sub = false;
        unsigned long subindex = 0;
        if (n > 4) {
            if (!strncasecmp(name + 4, "sub", 3) && all_hex(name + 7, n - 7)) {
                sub = true;
                subindex = n - 7 > 2 ? 0x100 : strtoul(name + 7, NULL, 16);
                if (subindex > 0xFF) return fail(p->err, eds, p->line, "[%s]: a sub-index beyond 0xFF", name);
            } else if (!strcasecmp(name + 4, "Name") || !strcasecmp(name + 4, "Value")) {
                return fail(p->err, eds, p->line, "[%s]: compact storage (CompactSubObj) is not supported", name);
            } else {
                return fail(p->err, eds, p->line, "[%s]: not a section of CiA 306 (an object is [XXXX] or [XXXXsubN])",
                            name);
            }
        }
        for (unsigned i = 0; i < eds->count; i++) {
            const co_eds_object_t *o = &eds->object[i];
            if (o->index == index && o->sub == sub && o->subindex == subindex)
                return fail(p->err, eds, p->line, "[%s]: a second time (first at line %u)", name, o->line);
        }
        if (eds->count == p->max_sections) return fail(p->err, eds, p->line, "[%s]: too many sections", name);
        co_eds_object_t *o = &eds->object[eds->count++];
        *o = (co_eds_object_t){
            .index = index, .subindex = (uint8_t)subindex, .sub = sub, .section = name, .line = p->line, .parent = -1
        };
        p->kind = SEC_OBJECT;
        p->obj = o;
        return 0;
    }
    for (unsigned i = 0; i < p->num_names; i++)
        if (!strcasecmp(p->names[i], name))
            return fail(p->err, eds, p->line, "[%s]: a second time (first at line %u)", name, p->name_lines[i]);
    p->names[p->num_names] = name;
    p->name_lines[p->num_names++] = p->line;
    p->kind = SEC_OTHER;
    for (int l = 0; l < LISTS; l++)
        if (!strcasecmp(name, list_names[l])) {
            p->kind = SEC_LIST;
            p->list = l;
            p->supported = -1;
            p->given = 0;
            eds->list_line[l] = p->line;
        }
    if (!strcasecmp(name, "FileInfo")) p->kind = SEC_FILE_INFO;
    if (!strcasecmp(name, "DeviceInfo")) {
        p->kind = SEC_DEVICE_INFO;
        eds->device_info_line = p->line;
    }
    if (!strcasecmp(name, "DeviceComissioning")) { /* CiA 306's spelling */
        p->kind = SEC_COMMISSIONING;
        eds->dcf = true;
    }
    return 0;
}

static int object_key(parse_t *p, const char *key, const char *value)
{
    co_eds_object_t *o = p->obj;
    for (co_eds_key_t k = 0; k < CO_EDS_KEYS; k++) {
        if (strcasecmp(key, key_names[k])) continue;
        if (o->key_line[k])
            return fail(p->err, p->eds, p->line, "[%s] %s=%s: given twice (first at line %u)", o->section, key_names[k],
                        value, o->key_line[k]);
        o->value[k] = value;
        o->key_line[k] = p->line;
        return 0;
    }
    if (!strcasecmp(key, "CompactSubObj")) {
        if (strcmp(value, "0") && strcmp(value, "0x0") && strcmp(value, "0x00"))
            return fail(p->err, p->eds, p->line, "[%s] CompactSubObj=%s: compact storage is not supported", o->section,
                        value);
        return 0;
    }
    for (unsigned i = 0; i < NUM_IGNORED; i++) {
        if (strcasecmp(key, ignored_keys[i])) continue;
        if (p->ignored_seen & 1u << i)
            return fail(p->err, p->eds, p->line, "[%s] %s=%s: given twice", o->section, key, value);
        p->ignored_seen |= 1u << i;
        return 0;
    }
    return fail(p->err, p->eds, p->line,
                "[%s] %s=%s: unknown key (CiA 306: ParameterName, ObjectType, DataType, "
                "AccessType, DefaultValue, PDOMapping, SubNumber, LowLimit, HighLimit, ParameterValue ...)",
                o->section, key, value);
}

/* A decimal key of a list ("3") or SupportedObjects, and its value, an object index. */
static int list_key(parse_t *p, const char *key, const char *value)
{
    const char *name = list_names[p->list];
    uint64_t v;
    bool hex;
    if (!strcasecmp(key, "SupportedObjects")) {
        if (p->supported >= 0)
            return fail(p->err, p->eds, p->line, "[%s] %s=%s: given twice (first at line %u)", name, key, value,
                        p->supported_line);
        if (!literal(value, strlen(value), &v, &hex) || v > 0xFFFF)
            return fail(p->err, p->eds, p->line, "[%s] %s=%s: not a count", name, key, value);
        p->supported = (long)v;
        p->supported_line = p->line;
        return 0;
    }
    char *end;
    unsigned long number = strtoul(key, &end, 10);
    if (*end || !isdigit((unsigned char)key[0]) || number == 0)
        return fail(p->err, p->eds, p->line, "[%s] %s=%s: not an entry (N=0xINDEX, N = 1 .. SupportedObjects)", name,
                    key, value);
    if (p->supported < 0 || number > (unsigned long)p->supported)
        return fail(p->err, p->eds, p->line, "[%s] %s=%s: beyond SupportedObjects%s%ld", name, key, value,
                    p->supported < 0 ? " (not given before it)" : "=", p->supported < 0 ? 0 : p->supported);
    if (!literal(value, strlen(value), &v, &hex) || v > 0xFFFF || v == 0)
        return fail(p->err, p->eds, p->line, "[%s] %s=%s: not an object index (0x0001 .. 0xFFFF)", name, key, value);
    for (unsigned i = 0; i < p->num_entries; i++) {
        const list_entry_t *e = &p->entry[i];
        if (e->index == v)
            return fail(p->err, p->eds, p->line, "[%s] %s=%s: already listed at line %u", name, key, value, e->line);
    }
    if (p->num_entries == p->max_entries)
        return fail(p->err, p->eds, p->line, "[%s] %s=%s: more entries than sections", name, key, value);
    p->entry[p->num_entries++] = (list_entry_t){ (uint16_t)v, (uint16_t)number, p->line, (uint8_t)p->list };
    if (number != p->given + 1)
        return fail(p->err, p->eds, p->line, "[%s] %s=%s: entry %lu out of order (%u expected)", name, key, value,
                    number, p->given + 1);
    p->given++;
    return 0;
}

static const unsigned baud_kbit[] = { 10, 20, 50, 125, 250, 500, 800, 1000 };

int co_eds_baudrate_bit(unsigned kbit)
{
    for (unsigned i = 0; i < sizeof baud_kbit / sizeof baud_kbit[0]; i++)
        if (baud_kbit[i] == kbit) return (int)i;
    return -1;
}

static int other_key(parse_t *p, const char *key, const char *value)
{
    co_eds_t *eds = p->eds;
    uint64_t v;
    bool hex;
    if (p->kind == SEC_DEVICE_INFO && !strncasecmp(key, "BaudRate_", 9)) {
        for (unsigned i = 0; i < sizeof baud_kbit / sizeof baud_kbit[0]; i++) {
            char k[16];
            snprintf(k, sizeof k, "BaudRate_%u", baud_kbit[i]);
            if (strcasecmp(key, k)) continue;
            if (p->baud_seen & 1u << i)
                return fail(p->err, eds, p->line, "[DeviceInfo] %s=%s: given twice", key, value);
            p->baud_seen |= 1u << i;
            if (!literal(value, strlen(value), &v, &hex) || v > 1)
                return fail(p->err, eds, p->line, "[DeviceInfo] %s=%s: not 0 or 1", key, value);
            if (v) eds->baudrates |= 1u << i;
            return 0;
        }
        return fail(p->err, eds, p->line,
                    "[DeviceInfo] %s=%s: not a bit rate of CiA 301 (10, 20, 50, 125, 250, "
                    "500, 800, 1000 kbit/s)",
                    key, value);
    }
    if (p->kind != SEC_COMMISSIONING) return 0;
    bool node = !strcasecmp(key, "NodeID"), baud = !strcasecmp(key, "Baudrate");
    if (!node && !baud) return 0;
    if (p->comm_seen & (node ? 1u : 2u))
        return fail(p->err, eds, p->line, "[DeviceComissioning] %s=%s: given twice", key, value);
    p->comm_seen |= node ? 1u : 2u;
    if (!literal(value, strlen(value), &v, &hex) || (node && (v < 1 || v > CO_NODE_MAX)) || (baud && v > 1000))
        return fail(p->err, eds, p->line, "[DeviceComissioning] %s=%s: not %s", key, value,
                    node ? "a node-ID (1 .. 127)" : "a bit rate in kbit/s");
    if (node) {
        eds->node_id = (int)v;
        eds->node_id_line = p->line;
    } else {
        eds->baudrate_kbit = (int64_t)v;
        eds->baudrate_line = p->line;
    }
    return 0;
}

static char *trim_end(char *s, char *end)
{
    while (end > s && (end[-1] == ' ' || end[-1] == '\t')) end--;
    *end = 0;
    return s;
}

static int parse_line(parse_t *p, char *s)
{
    if (!*s) return 0;
    if (*s == ' ' || *s == '\t') {
        char *c = s;
        while (*c == ' ' || *c == '\t') c++;
        if (!*c) return 0;
        return fail(p->err, p->eds, p->line,
                    "%.60s: a line that begins with white space (INI continuation lines are "
                    "not CiA 306)",
                    c);
    }
    if (*s == ';' || *s == '#') return 0;
    for (char *c = s + 1; *c; c++) /* a comment after white space, as python canopen reads it */
        if (*c == ';' && (c[-1] == ' ' || c[-1] == '\t')) {
            *c = 0;
            break;
        }
    trim_end(s, s + strlen(s));
    if (*s == '[') {
        char *close = strchr(s, ']');
        if (!close || close[1] || close == s + 1 || strchr(s + 1, '['))
            return fail(p->err, p->eds, p->line, "%.60s: not a section header ([NAME])", s);
        *close = 0;
        return begin_section(p, s + 1);
    }
    char *eq = strchr(s, '=');
    if (!eq) return fail(p->err, p->eds, p->line, "%.60s: neither [SECTION] nor KEY=VALUE", s);
    char *key = trim_end(s, eq), *value = eq + 1;
    while (*value == ' ' || *value == '\t') value++;
    if (!*key) return fail(p->err, p->eds, p->line, "=%.60s: a value without a key", value);
    if (p->kind == SEC_NONE)
        return fail(p->err, p->eds, p->line, "%s=%.60s: a key before the first [SECTION]", key, value);
    if (p->kind == SEC_OBJECT) return object_key(p, key, value);
    if (p->kind == SEC_LIST) return list_key(p, key, value);
    return other_key(p, key, value);
}

/* --- the whole file: sub-sections to their objects, the lists to the objects -------------- */

static int which_list(uint16_t index)
{
    if (index == 0x1000 || index == 0x1001 || index == 0x1018) return LIST_MANDATORY;
    return index >= 0x2000 && index < 0x6000 ? LIST_MANUFACTURER : LIST_OPTIONAL;
}

static int cross_check(parse_t *p)
{
    co_eds_t *eds = p->eds;
    bool file_info = false;
    for (unsigned i = 0; i < p->num_names; i++) file_info |= !strcasecmp(p->names[i], "FileInfo");
    if (!file_info) return fail(p->err, eds, 0, "no [FileInfo] section (CiA 306: every EDS has one)");
    if (!eds->device_info_line) return fail(p->err, eds, 0, "no [DeviceInfo] section (CiA 306: every EDS has one)");
    for (unsigned i = 0; i < eds->count; i++) {
        co_eds_object_t *s = &eds->object[i];
        if (!s->sub) continue;
        for (unsigned j = 0; j < eds->count; j++)
            if (!eds->object[j].sub && eds->object[j].index == s->index) s->parent = (int)j;
        if (s->parent < 0)
            return fail(p->err, eds, s->line, "[%s]: a sub-section without its object (no [%04X])", s->section,
                        s->index);
        const co_eds_object_t *o = &eds->object[s->parent];
        if (o->object_type != CO_EDS_ARRAY && o->object_type != CO_EDS_RECORD)
            return fail(p->err, eds, s->line, "[%s]: [%s] is a VAR (line %u): it has no sub-sections", s->section,
                        o->section, o->line);
    }
    for (unsigned i = 0; i < eds->count; i++) {
        co_eds_object_t *o = &eds->object[i];
        if (o->sub || (o->object_type != CO_EDS_ARRAY && o->object_type != CO_EDS_RECORD)) continue;
        unsigned subs = 0;
        bool sub0 = false;
        for (unsigned j = 0; j < eds->count; j++)
            if (eds->object[j].sub && eds->object[j].parent == (int)i) {
                subs++;
                sub0 |= eds->object[j].subindex == 0;
            }
        if (subs != o->sub_number)
            return fail(p->err, eds, o->key_line[CO_EDS_KEY_SUB_NUMBER],
                        "[%s] SubNumber=%s: %u sub-section%s [%04Xsub...] in the file", o->section,
                        o->value[CO_EDS_KEY_SUB_NUMBER], subs, subs == 1 ? "" : "s", o->index);
        if (!sub0)
            return fail(p->err, eds, o->line, "[%s]: no [%04Xsub0] (the highest sub-index of an ARRAY or RECORD)",
                        o->section, o->index);
    }
    for (unsigned e = 0; e < p->num_entries; e++) {
        const list_entry_t *le = &p->entry[e];
        co_eds_object_t *o = (co_eds_object_t *)co_eds_find_object(eds, le->index);
        if (!o)
            return fail(p->err, eds, le->line, "[%s] %u=0x%04X: listed, but no [%04X] in the file",
                        list_names[le->list], le->number, le->index, le->index);
        int want = which_list(le->index);
        if (want != le->list)
            return fail(p->err, eds, le->line, "[%s] %u=0x%04X: belongs in [%s]", list_names[le->list], le->number,
                        le->index, list_names[want]);
        o->list_line = le->line;
    }
    for (unsigned i = 0; i < eds->count; i++) {
        const co_eds_object_t *o = &eds->object[i];
        if (!o->sub && !o->list_line)
            return fail(p->err, eds, o->line, "[%s]: not listed in [%s]", o->section, list_names[which_list(o->index)]);
    }
    return 0;
}

static unsigned count_sections(const char *text, size_t len)
{
    unsigned n = 0;
    for (size_t i = 0; i < len; i++)
        if (text[i] == '[' && (i == 0 || text[i - 1] == '\n')) n++;
    return n;
}

void co_eds_free(co_eds_t *eds)
{
    free(eds->text);
    eds->text = NULL;
    eds->object = NULL;
    eds->count = 0;
}

int co_eds_parse(co_eds_t *eds, const char *path, const char *text, size_t len, char err[ERR_LEN])
{
    memset(eds, 0, sizeof *eds);
    snprintf(eds->path, sizeof eds->path, "%s", path);
    if (len > CO_EDS_FILE_MAX) return fail(err, eds, 0, "%zu bytes: larger than %u", len, CO_EDS_FILE_MAX);
    unsigned sections = count_sections(text, len);
    if (sections > CO_EDS_SECTIONS_MAX)
        return fail(err, eds, 0, "%u sections: more than %u", sections, CO_EDS_SECTIONS_MAX);
    /* one allocation: the text, the sections, the lists' entries, the other sections' names */
    size_t objects = sections * sizeof(co_eds_object_t), entries = sections * sizeof(list_entry_t),
           names = sections * (sizeof(char *) + sizeof(unsigned));
    char *block = malloc(objects + entries + names + len + 1);
    if (!block) return fail(err, eds, 0, "out of memory");
    parse_t p = { .eds = eds, .err = err, .max_sections = sections, .max_entries = sections };
    eds->object = (co_eds_object_t *)block;
    p.entry = (list_entry_t *)(block + objects);
    p.names = (const char **)(block + objects + entries);
    p.name_lines = (unsigned *)(block + objects + entries + sections * sizeof(char *));
    eds->text = block;
    char *copy = block + objects + entries + names;
    memcpy(copy, text, len);
    copy[len] = 0;
    int rc = 0;
    char *s = copy;
    if (len >= 3 && !memcmp(s, "\xEF\xBB\xBF", 3)) s += 3; /* a UTF-8 byte order mark */
    for (char *end = copy + len; rc == 0 && s < end;) {
        p.line++;
        char *nl = memchr(s, '\n', (size_t)(end - s));
        char *stop = nl ? nl : end;
        if ((size_t)(stop - s) >= CO_EDS_LINE_MAX)
            rc = fail(err, eds, p.line, "a line longer than %u characters", CO_EDS_LINE_MAX - 1);
        else if (memchr(s, 0, (size_t)(stop - s))) rc = fail(err, eds, p.line, "a NUL byte (not a text file)");
        else {
            if (stop > s && stop[-1] == '\r') stop[-1] = 0;
            *stop = 0;
            rc = parse_line(&p, s);
        }
        s = stop + 1;
    }
    if (rc == 0) rc = end_section(&p);
    if (rc == 0) rc = cross_check(&p);
    if (rc) {
        co_eds_free(eds);
        return -1;
    }
    return 0;
}

int co_eds_load(co_eds_t *eds, const char *path, char err[ERR_LEN])
{
    memset(eds, 0, sizeof *eds);
    snprintf(eds->path, sizeof eds->path, "%s", path);
    FILE *f = fopen(path, "rb");
    if (!f) return fail(err, eds, 0, "cannot open: %s", strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) || !S_ISREG(st.st_mode)) {
        fclose(f);
        return fail(err, eds, 0, "not a regular file");
    }
    if ((uint64_t)st.st_size > CO_EDS_FILE_MAX) {
        fclose(f);
        return fail(err, eds, 0, "%lld bytes: larger than %u", (long long)st.st_size, CO_EDS_FILE_MAX);
    }
    char *text = malloc((size_t)st.st_size + 1);
    size_t got = text ? fread(text, 1, (size_t)st.st_size, f) : 0;
    bool bad = !text || ferror(f);
    fclose(f);
    if (bad) {
        free(text);
        return fail(err, eds, 0, "cannot read: %s", strerror(errno));
    }
    int rc = co_eds_parse(eds, path, text, got, err);
    free(text);
    return rc;
}

/* --- a master's uses ------------------------------------------------------------------------ */

static void describe_use(const co_eds_use_t *u, char *out, size_t len)
{
    switch (u->kind) {
    case CO_EDS_SDO_WRITE:
        if (u->has_value) snprintf(out, len, "the master writes it by SDO (%s%X)", u->value > 9 ? "0x" : "", u->value);
        else snprintf(out, len, "the master writes it by SDO");
        break;
    case CO_EDS_SDO_READ: snprintf(out, len, "the master reads it by SDO"); break;
    case CO_EDS_RPDO: snprintf(out, len, "the master maps it in RPDO%u (written by PDO)", u->pdo); break;
    case CO_EDS_TPDO: snprintf(out, len, "the master maps it in TPDO%u (read by PDO)", u->pdo); break;
    }
}

/* "node 1: 0x1600:2 (RPDO1 mapping / Mapped object 2)" */
static void describe_object(const co_eds_t *eds, int node, const co_eds_use_t *u, const co_eds_object_t *o, char *out,
                            size_t len)
{
    const co_eds_object_t *parent = o && o->sub ? &eds->object[o->parent] : NULL;
    if (!o) snprintf(out, len, "node %d: 0x%04X:%u (%s)", node, u->index, u->subindex, co_index_name(u->index));
    else if (parent)
        snprintf(out, len, "node %d: 0x%04X:%u (%s / %s)", node, u->index, u->subindex, parent->value[CO_EDS_KEY_NAME],
                 o->value[CO_EDS_KEY_NAME]);
    else snprintf(out, len, "node %d: 0x%04X:%u (%s)", node, u->index, u->subindex, o->value[CO_EDS_KEY_NAME]);
}

static int use_fail(char *err, const co_eds_t *eds, int node, const co_eds_use_t *u, const co_eds_object_t *o,
                    co_eds_key_t k, const char *why)
{
    char what[200], use[100];
    describe_object(eds, node, u, o, what, sizeof what);
    describe_use(u, use, sizeof use);
    if (o->value[k])
        return fail(err, eds, o->key_line[k], "[%s] %s=%s: %s %s: %s", o->section, key_names[k], o->value[k], what, why,
                    use);
    return fail(err, eds, o->line, "[%s] (no %s): %s %s: %s", o->section, key_names[k], what, why, use);
}

static int check_use(const co_eds_t *eds, int node, const co_eds_use_t *u, char *err)
{
    char what[200], use[100], why[120];
    const co_eds_object_t *object = co_eds_find_object(eds, u->index), *o = co_eds_find(eds, u->index, u->subindex);
    if (!o && u->optional) return 0;
    if (!object) {
        describe_object(eds, node, u, NULL, what, sizeof what);
        describe_use(u, use, sizeof use);
        int list = which_list(u->index);
        if (eds->list_line[list])
            return fail(err, eds, eds->list_line[list], "[%s]: %s: not in the EDS: %s", list_names[list], what, use);
        return fail(err, eds, 0, "no [%s]: %s: not in the EDS: %s", list_names[list], what, use);
    }
    if (!o) {
        describe_object(eds, node, u, NULL, what, sizeof what);
        describe_use(u, use, sizeof use);
        return fail(err, eds, object->line, "[%s]: %s: no sub-index %u in the EDS (\"%s\"): %s", object->section, what,
                    u->subindex, object->value[CO_EDS_KEY_NAME], use);
    }
    bool write = u->kind == CO_EDS_SDO_WRITE || u->kind == CO_EDS_RPDO;
    if (write && !co_eds_writable(o->access))
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_ACCESS, "is not writable");
    if (!write && !co_eds_readable(o->access))
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_ACCESS, "is not readable");
    if (u->kind == CO_EDS_RPDO && o->access == CO_EDS_RWR)
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_ACCESS, "maps to TPDOs only (rwr: process input)");
    if (u->kind == CO_EDS_TPDO && o->access == CO_EDS_RWW)
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_ACCESS, "maps to RPDOs only (rww: process output)");
    unsigned size = co_eds_type_size(o->data_type);
    if (size && u->size && size != u->size) {
        snprintf(why, sizeof why, "is %s, %u byte%s, and %u bytes are %s", co_eds_type_name(o->data_type), size,
                 size == 1 ? "" : "s", u->size, u->kind == CO_EDS_RPDO || u->kind == CO_EDS_TPDO ? "mapped" : "moved");
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_DATA_TYPE, why);
    }
    if ((u->kind == CO_EDS_RPDO || u->kind == CO_EDS_TPDO) && !o->pdo_mapping)
        return use_fail(err, eds, node, u, o, CO_EDS_KEY_PDO, "may not be mapped to a PDO");
    if (u->kind != CO_EDS_SDO_WRITE || !u->has_value || !co_eds_type_integer(o->data_type) || size > 4) return 0;
    int64_t value = co_eds_type_signed(o->data_type) ? sign_extend(u->value, size) : (int64_t)u->value;
    for (co_eds_key_t k = CO_EDS_KEY_LOW; k <= CO_EDS_KEY_HIGH; k++) {
        int64_t limit;
        int rc = co_eds_key_number(eds, o, k, node, &limit, err);
        if (rc < 0) return -1;
        if (rc && (k == CO_EDS_KEY_LOW ? value < limit : value > limit)) {
            snprintf(why, sizeof why, "does not take %lld (%s the limit)", (long long)value,
                     k == CO_EDS_KEY_LOW ? "below" : "above");
            return use_fail(err, eds, node, u, o, k, why);
        }
    }
    return 0;
}

int co_eds_check_uses(const co_eds_t *eds, int node_id, const co_eds_use_t *use, unsigned n, char err[ERR_LEN])
{
    for (unsigned i = 0; i < n; i++)
        if (check_use(eds, node_id, &use[i], err)) return -1;
    return 0;
}

/* --- a node's dictionary ---------------------------------------------------------------------- */

static int od_fail(char *err, const co_eds_t *eds, int node, const co_eds_object_t *o, co_eds_key_t k, const char *fmt,
                   ...) __attribute__((format(printf, 6, 7)));
static int od_fail(char *err, const co_eds_t *eds, int node, const co_eds_object_t *o, co_eds_key_t k, const char *fmt,
                   ...)
{
    char what[200], why[200];
    co_eds_use_t u = { .index = o->index, .subindex = o->subindex };
    describe_object(eds, node, &u, o, what, sizeof what);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    if (o->value[k])
        return fail(err, eds, o->key_line[k], "[%s] %s=%s: %s: %s", o->section, key_names[k], o->value[k], what, why);
    return fail(err, eds, o->line, "[%s] (no %s): %s: %s", o->section, key_names[k], what, why);
}

static const char *od_access(uint8_t flags)
{
    switch (flags & CO_OD_RW) {
    case CO_OD_R: return "read-only";
    case CO_OD_W: return "write-only";
    case CO_OD_RW: return "read-write";
    }
    return "not accessible";
}

/* The bytes of a byte object's EDS value TEXT (hexadecimal digits, blanks between, for OCTET_STRING
 * and DOMAIN; the text itself for the strings) equal to DATA[0..LEN)? */
static bool same_bytes(const char *text, uint16_t type, const uint8_t *data, uint32_t len)
{
    if (type != CO_DT_OCTET_STRING && type != CO_DT_DOMAIN) return strlen(text) == len && !memcmp(text, data, len);
    uint32_t n = 0;
    for (const char *c = text; *c; c++) {
        if (*c == ' ') continue;
        char pair[3] = { c[0], c[1], 0 };
        if (!c[1] || n == len || strtoul(pair, NULL, 16) != data[n]) return false;
        n++;
        c++;
    }
    return n == len;
}

/* A byte object (co_od's CO_OD_BYTES): its type and bytes; the access was compared. */
static int check_od_bytes(const co_eds_t *eds, const co_od_entry_t *e, const co_eds_object_t *o, int node, char *err)
{
    if (o->data_type != e->type)
        return od_fail(err, eds, node, o, CO_EDS_KEY_DATA_TYPE, "%s, and the node's dictionary has a %s",
                       co_eds_type_name(o->data_type),
                       co_eds_type_name(e->type) ? co_eds_type_name(e->type) : "byte object");
    if (o->pdo_mapping) return od_fail(err, eds, node, o, CO_EDS_KEY_PDO, "the node's dictionary does not map it");
    co_eds_key_t k;
    const char *text = co_eds_value_text(o, &k);
    if (text && same_bytes(text, o->data_type, e->data, e->length)) return 0;
    if (e->type == CO_OD_VISIBLE_STRING)
        return od_fail(err, eds, node, o, k, "the node's dictionary holds \"%.*s\"",
                       (int)(e->length > 80 ? 80 : e->length), (const char *)e->data);
    return od_fail(err, eds, node, o, k, "the node's dictionary holds %u bytes", e->length);
}

static int check_od_entry(const co_eds_t *eds, const co_od_entry_t *e, int node, char *err)
{
    const co_eds_object_t *o = co_eds_find(eds, e->index, e->subindex);
    if (!o) {
        co_eds_use_t u = { .index = e->index, .subindex = e->subindex };
        char what[200];
        describe_object(eds, node, &u, NULL, what, sizeof what);
        const co_eds_object_t *object = co_eds_find_object(eds, e->index);
        int list = which_list(e->index);
        if (object)
            return fail(err, eds, object->line, "[%s]: %s: in the node's dictionary, not in the EDS", object->section,
                        what);
        return fail(err, eds, eds->list_line[list], "[%s]: %s: in the node's dictionary, not in the EDS",
                    list_names[list], what);
    }
    uint8_t access = o->access == CO_EDS_WO ? CO_OD_W : co_eds_writable(o->access) ? CO_OD_RW : CO_OD_R;
    if (access != (e->flags & CO_OD_RW))
        return od_fail(err, eds, node, o, CO_EDS_KEY_ACCESS, "the node's dictionary has it %s", od_access(e->flags));
    if (e->flags & CO_OD_BYTES) return check_od_bytes(eds, e, o, node, err);
    unsigned size = co_eds_type_size(o->data_type);
    bool is_signed = co_eds_type_signed(o->data_type);
    if (!co_eds_type_integer(o->data_type) || size != e->size || is_signed != !!(e->flags & CO_OD_SIGNED))
        return od_fail(err, eds, node, o, CO_EDS_KEY_DATA_TYPE, "%s, and the node's dictionary has %u bytes %s",
                       co_eds_type_name(o->data_type), e->size, e->flags & CO_OD_SIGNED ? "signed" : "unsigned");
    if (o->pdo_mapping != !!(e->flags & CO_OD_PDO))
        return od_fail(err, eds, node, o, CO_EDS_KEY_PDO, "the node's dictionary %s",
                       e->flags & CO_OD_PDO ? "maps it" : "does not map it");
    bool range = e->flags & CO_OD_RANGE;
    for (co_eds_key_t k = CO_EDS_KEY_LOW; k <= CO_EDS_KEY_HIGH; k++) {
        int64_t limit = 0, want = k == CO_EDS_KEY_LOW ? e->min : e->max;
        if (co_eds_key_number(eds, o, k, node, &limit, err) < 0) return -1;
        if (!range && o->value[k]) return od_fail(err, eds, node, o, k, "the node's dictionary takes any value");
        if (range && (!o->value[k] || limit != want))
            return od_fail(err, eds, node, o, k, "the node's dictionary takes %lld .. %lld", (long long)e->min,
                           (long long)e->max);
    }
    co_eds_key_t k;
    co_eds_value_text(o, &k);
    uint64_t raw;
    int rc = co_eds_value(eds, o, node, &raw, err);
    if (rc < 0) return -1;
    uint32_t held = co_od_get(e);
    if (rc == 0 || raw != held)
        return od_fail(err, eds, node, o, k, "the node's dictionary holds %lld (0x%X)",
                       (long long)co_od_number(e, held), held);
    return 0;
}

int co_eds_check_od(const co_eds_t *eds, const co_od_t *od, int node_id, char err[ERR_LEN])
{
    for (unsigned i = 0; i < od->count; i++)
        if (check_od_entry(eds, &od->entry[i], node_id, err)) return -1;
    for (unsigned i = 0; i < eds->count; i++) {
        const co_eds_object_t *o = &eds->object[i];
        if (o->object_type == CO_EDS_ARRAY || o->object_type == CO_EDS_RECORD) continue;
        if (!co_od_find(od, o->index, o->subindex)) {
            char what[200];
            co_eds_use_t u = { .index = o->index, .subindex = o->subindex };
            describe_object(eds, node_id, &u, o, what, sizeof what);
            return fail(err, eds, o->line, "[%s]: %s: in the EDS, not in the node's dictionary", o->section, what);
        }
    }
    return 0;
}
