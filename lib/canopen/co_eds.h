/* co_eds.h - CiA 306 electronic data sheets (EDS) and device configuration files (DCF): what a
 * device's object dictionary holds, read from its INI file, and the check of what a master will
 * do to the device against it.
 *
 *   co_eds_t eds;
 *   if (co_eds_load(&eds, "config/eds/hilrig-drive.eds", err)) die(err);  // one allocation
 *   const co_eds_object_t *o = co_eds_find(&eds, 0x1017, 0);
 *   uint64_t v; co_eds_value(&eds, o, node_id, &v, err);                  // DefaultValue / ParameterValue
 *   co_eds_use_t use[64]; n = co_master_node_uses(nd, use, 64);          // what the master does
 *   if (co_eds_check_uses(&eds, node_id, use, n, err)) die(err);
 *   co_eds_free(&eds);
 *
 * Read: [FileInfo], [DeviceInfo], [DeviceComissioning] (a DCF's NodeID, Baudrate), the lists
 * [MandatoryObjects] / [OptionalObjects] / [ManufacturerObjects] (SupportedObjects=N, 1=0x1000 ...)
 * and the object sections [1018], [1018sub1] with ParameterName, ObjectType (0x7 VAR by default,
 * 0x8 ARRAY, 0x9 RECORD, 0x2 DOMAIN), DataType (CiA 301's 0x0001 BOOLEAN .. 0x001B UNSIGNED64),
 * AccessType (ro, wo, rw, rwr, rww, const; any case), DefaultValue, ParameterValue (DCF),
 * PDOMapping, SubNumber, LowLimit, HighLimit, ObjFlags, Denotation, UploadFile, DownloadFile.
 * Integers are decimal, hexadecimal (0x) or octal (a leading 0), optionally with "$NODEID+" (or
 * "+$NODEID") added; a hexadecimal value of a signed type may be its two's complement (0xFF of an
 * INTEGER8 is -1). Comments: lines starting ';' or '#', and ';' after white space.
 * The file is hostile until read: its size, its lines' length and the number of sections are
 * bounded; malformed lines, unknown keys, duplicate sections and keys, a sub-section without its
 * object, a SubNumber that is not the count of sub-sections, an object listed but missing (or
 * present but not listed, or in the wrong list), unknown data and access types, values that do
 * not parse or lie beyond their type or limits: each one error, one line:
 *   config/eds/hilrig-drive.eds:88: [6060] AccessType=rx: not an access type (ro, wo, rw, rwr, rww, const)
 * Not supported (refused with a message): compact storage (CompactSubObj, [1003Name], [1003Value]),
 * data type definitions (ObjectType 0x5, 0x6), modules. Start-up only: co_eds_load allocates once. */
#ifndef HILRIG_CO_EDS_H
#define HILRIG_CO_EDS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "core/err.h"
#include "canopen/co_od.h"

#define CO_EDS_FILE_MAX (1u << 20) /* bytes */
#define CO_EDS_LINE_MAX 1024       /* characters in a line, its end included */
#define CO_EDS_SECTIONS_MAX 4096

/* Object codes (CiA 301 table 42) */
enum { CO_EDS_DOMAIN = 0x2, CO_EDS_VAR = 0x7, CO_EDS_ARRAY = 0x8, CO_EDS_RECORD = 0x9 };

/* Data types (CiA 301 table 44) */
enum {
    CO_DT_BOOLEAN = 0x0001,
    CO_DT_INTEGER8 = 0x0002,
    CO_DT_INTEGER16 = 0x0003,
    CO_DT_INTEGER32 = 0x0004,
    CO_DT_UNSIGNED8 = 0x0005,
    CO_DT_UNSIGNED16 = 0x0006,
    CO_DT_UNSIGNED32 = 0x0007,
    CO_DT_REAL32 = 0x0008,
    CO_DT_VISIBLE_STRING = 0x0009,
    CO_DT_OCTET_STRING = 0x000A,
    CO_DT_UNICODE_STRING = 0x000B,
    CO_DT_TIME_OF_DAY = 0x000C,
    CO_DT_TIME_DIFFERENCE = 0x000D,
    CO_DT_DOMAIN = 0x000F,
    CO_DT_INTEGER24 = 0x0010,
    CO_DT_REAL64 = 0x0011,
    CO_DT_INTEGER40 = 0x0012,
    CO_DT_INTEGER48 = 0x0013,
    CO_DT_INTEGER56 = 0x0014,
    CO_DT_INTEGER64 = 0x0015,
    CO_DT_UNSIGNED24 = 0x0016,
    CO_DT_UNSIGNED40 = 0x0018,
    CO_DT_UNSIGNED48 = 0x0019,
    CO_DT_UNSIGNED56 = 0x001A,
    CO_DT_UNSIGNED64 = 0x001B,
};

/* The keys of an object section; the names as CiA 306 writes them: co_eds_key_name(). */
typedef enum {
    CO_EDS_KEY_NAME, /* ParameterName */
    CO_EDS_KEY_OBJECT_TYPE,
    CO_EDS_KEY_DATA_TYPE,
    CO_EDS_KEY_ACCESS,
    CO_EDS_KEY_DEFAULT,
    CO_EDS_KEY_PARAMETER, /* ParameterValue (DCF) */
    CO_EDS_KEY_PDO,       /* PDOMapping */
    CO_EDS_KEY_SUB_NUMBER,
    CO_EDS_KEY_LOW,
    CO_EDS_KEY_HIGH,
    CO_EDS_KEYS
} co_eds_key_t;

/* The access types (CiA 306): rwr is read/write mappable to a TPDO only, rww to an RPDO only. */
typedef enum { CO_EDS_RO, CO_EDS_WO, CO_EDS_RW, CO_EDS_RWR, CO_EDS_RWW, CO_EDS_CONST } co_eds_access_t;

/* One object section ([1017]) or sub-section ([1018sub1]); text points into the loaded file. */
typedef struct {
    uint16_t index;
    uint8_t subindex;       /* 0 for an object section */
    bool sub;               /* a sub-section */
    const char *section;    /* the name as written between the brackets */
    unsigned line;          /* the header's */
    uint8_t object_type;    /* CO_EDS_VAR ... */
    uint16_t data_type;     /* CO_DT_*; 0 for an ARRAY or RECORD's own section */
    co_eds_access_t access; /* of a VAR or sub-section */
    bool pdo_mapping;
    uint8_t sub_number;             /* ARRAY, RECORD: how many sub-sections */
    const char *value[CO_EDS_KEYS]; /* as written; NULL: not given */
    unsigned key_line[CO_EDS_KEYS]; /* 0: not given */
    unsigned list_line;             /* the line of the *Objects list that names it (objects) */
    int parent;                     /* a sub-section's object (an index into eds->object) */
} co_eds_object_t;

typedef struct {
    char path[256]; /* as given, named in messages */
    char *text;     /* the file, split in place */
    co_eds_object_t *object;
    unsigned count;
    unsigned list_line[3]; /* [MandatoryObjects], [OptionalObjects], [ManufacturerObjects]; 0: absent */
    int node_id;           /* a DCF's [DeviceComissioning] NodeID, else 0 */
    unsigned node_id_line;
    int64_t baudrate_kbit; /* a DCF's Baudrate, else 0 */
    unsigned baudrate_line;
    unsigned baudrates; /* [DeviceInfo] BaudRate_N=1: bit i of 10, 20, 50, 125, 250, 500, 800, 1000 */
    unsigned device_info_line;
    bool dcf; /* it has [DeviceComissioning] */
} co_eds_t;

/* The bit of EDS->baudrates for KBIT ([DeviceInfo] BaudRate_KBIT), -1 for a rate CiA 301 does not list. */
int co_eds_baudrate_bit(unsigned kbit);

/* Reads and checks PATH. 0, or -1 with the one-line error in ERR (nothing left allocated). */
int co_eds_load(co_eds_t *eds, const char *path, char err[ERR_LEN]);
/* The same from TEXT of LEN bytes (a test's, or a file read otherwise), PATH named in messages. */
int co_eds_parse(co_eds_t *eds, const char *path, const char *text, size_t len, char err[ERR_LEN]);
void co_eds_free(co_eds_t *eds);

/* The entry at INDEX:SUB: a VAR's own section for sub 0, else the sub-section. NULL when none. */
const co_eds_object_t *co_eds_find(const co_eds_t *eds, uint16_t index, uint8_t subindex);
/* The object section of INDEX (a VAR, ARRAY or RECORD). NULL when none. */
const co_eds_object_t *co_eds_find_object(const co_eds_t *eds, uint16_t index);

/* Bytes of a data type's value: 1 .. 8; 0 for the strings and DOMAIN (any length). */
unsigned co_eds_type_size(uint16_t data_type);
bool co_eds_type_signed(uint16_t data_type);
bool co_eds_type_integer(uint16_t data_type);     /* BOOLEAN, INTEGERn, UNSIGNEDn */
const char *co_eds_type_name(uint16_t data_type); /* "UNSIGNED32"; NULL for none of CiA 301's */
const char *co_eds_access_name(co_eds_access_t a);
const char *co_eds_key_name(co_eds_key_t k);
bool co_eds_readable(co_eds_access_t a);
bool co_eds_writable(co_eds_access_t a);

/* The value the device has (DCF: ParameterValue, else DefaultValue) of an integer entry, with
 * $NODEID = NODE_ID: its raw bits in the type's size (two's complement). 1 with a value, 0 when
 * the entry has none, -1 with ERR when it is beyond the type (with this node-ID). */
int co_eds_value(const co_eds_t *eds, const co_eds_object_t *o, int node_id, uint64_t *raw, char err[ERR_LEN]);
/* The same as a number (sign-extended for a signed type). */
int co_eds_number(const co_eds_t *eds, const co_eds_object_t *o, int node_id, int64_t *number, char err[ERR_LEN]);
/* The same for any of its integer keys K (DefaultValue, ParameterValue, LowLimit, HighLimit). */
int co_eds_key_raw(const co_eds_t *eds, const co_eds_object_t *o, co_eds_key_t k, int node_id, uint64_t *raw,
                   char err[ERR_LEN]);
int co_eds_key_number(const co_eds_t *eds, const co_eds_object_t *o, co_eds_key_t k, int node_id, int64_t *number,
                      char err[ERR_LEN]);
/* Its text (which key: DCF's ParameterValue, else DefaultValue); NULL when none. */
const char *co_eds_value_text(const co_eds_object_t *o, co_eds_key_t *key);

/* --- what a master does to a node, checked against the node's EDS --- */
typedef enum {
    CO_EDS_SDO_WRITE, /* a download during the configuration */
    CO_EDS_SDO_READ,  /* an upload */
    CO_EDS_RPDO,      /* mapped in one of the node's RPDOs: written by PDO */
    CO_EDS_TPDO,      /* mapped in one of the node's TPDOs: read by PDO */
} co_eds_use_kind_t;

typedef struct {
    uint16_t index;
    uint8_t subindex;
    uint8_t size; /* bytes; 0: any (a string, a DOMAIN) */
    co_eds_use_kind_t kind;
    uint8_t pdo;    /* RPDO, TPDO: its number, 1 .. 512 as CiA 301 counts */
    bool has_value; /* SDO_WRITE: the value written */
    uint32_t value;
    bool optional; /* an object the master does without when the node has none (0x1008) */
} co_eds_use_t;

/* Every use against EDS for NODE_ID: the entry exists, its access allows the use (writable for
 * SDO writes and RPDOs, readable for reads and TPDOs), its data type's size is the use's, a
 * mapped entry has PDOMapping=1, a written value is within the type and LowLimit..HighLimit; an
 * optional use passes when the EDS has no such entry.
 * 0, or -1 with the first failure in ERR, naming the file and line, the section and key, the node
 * and the object (index:sub and its name):
 *   config/eds/hilrig-drive.eds:88: [6060] AccessType=ro: node 1: 0x6060:0 "Modes of operation"
 *   is not writable: the master writes it by SDO (9) */
int co_eds_check_uses(const co_eds_t *eds, int node_id, const co_eds_use_t *use, unsigned n, char err[ERR_LEN]);

/* --- a node's own dictionary against its EDS --- */
/* OD (a slave's dictionary, as co_node builds it, with $NODEID = NODE_ID) and EDS agree entry by
 * entry, both ways: each entry of OD is in the EDS with its access (ro and const: read-only, wo,
 * rw/rwr/rww: read-write), its data type's size and signedness, PDOMapping, limits (LowLimit ..
 * HighLimit: the entry's range, or none) and value (the EDS's ParameterValue or DefaultValue: what
 * OD holds now; a byte object's type is the EDS's VISIBLE_STRING, OCTET_STRING or DOMAIN and its
 * bytes the value's: the text, or its hexadecimal digits); each VAR and sub-section of the EDS is
 * in OD. 0, or -1 with the first difference:
 *   config/eds/hilrig-drive.eds:120: [1017] DataType=0x0005: node 1: 0x1017:0 (Producer heartbeat
 *   time): UNSIGNED8, 1 byte, and the node's dictionary has 2 bytes unsigned */
int co_eds_check_od(const co_eds_t *eds, const co_od_t *od, int node_id, char err[ERR_LEN]);

#endif
