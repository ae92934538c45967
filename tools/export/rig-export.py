#!/usr/bin/env python3
"""rig-export: one run's LCM log as MCAP (Foxglove, Lichtblick, PlotJuggler) or as CSV files.

    rig-export RUN [--mcap FILE] [--csv DIR] [--partial]

RUN is a run folder (scripts/launch.sh --out DIR: its log.lcm is read) or an LCM log file.
Every event is decoded by its type's fingerprint (so a prefixed channel, a SHADOW_ channel or a
log of another rig decodes the same) with lcm-gen's Python types; events of a type that is not
the rig's are skipped and counted on stderr. The seal every rig message ends in (lib/core/seal.h)
becomes the field `_seal` (role, pid, id, counter, sent_us).

--mcap FILE  JSON message encoding, one JSON schema per LCM type, generated from lcmtypes/*.lcm
             (schema name = the LCM type, rig.state_t); topic = the LCM channel; log time = the
             log's receive time, publish time = the message's utime, both in ns. NaN and
             infinities, which JSON lacks, are null. Needs the `mcap` package (build/venv).
--csv DIR    one CSV per channel (DIR/CHANNEL.csv): log_time_us, then the fields in .lcm order;
             nested types as lateness.p50; arrays by index (strain.0) or, where the message names
             its entries (joint_name, value_name, name), by name (R1.position, as rig-logcsv);
             joint arrays of messages without names take the joints of the log's first state.
             Doubles print so that they read back bit for bit (nan, inf as such).
--partial    a log whose last event is cut off (a record that ended on a full disk): export the
             whole events before it instead of failing.

Outputs are written under a temporary name and renamed when the whole log has been read: a bad
input leaves none. Exit 0 ok, 1 bad input (one line naming the file and the cause), 2 usage.
"""
import argparse
import csv
import importlib
import importlib.util
import io
import json
import math
import os
import re
import shutil
import struct
import sys
import tempfile

PROGRAM = "rig-export"
# From a source tree (tools/export/) or installed (PREFIX/bin/rig-export, the types and the .lcm
# files in PREFIX/share/hilrig): both are found beside the script.
HERE = os.path.dirname(os.path.realpath(__file__))  # build/bin/rig-export links to tools/export/
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
if os.path.isdir(os.path.join(ROOT, "build", "gen", "python")):
    TYPES, LCMTYPES = os.path.join(ROOT, "build", "gen", "python"), os.path.join(ROOT, "lcmtypes")
    VENV_PYTHON = os.path.join(ROOT, "build", "venv", "bin", "python")
else:
    SHARE = os.path.normpath(os.path.join(HERE, "..", "share", "hilrig"))
    TYPES, LCMTYPES, VENV_PYTHON = os.path.join(SHARE, "python"), os.path.join(SHARE, "lcmtypes"), None
sys.path.insert(0, TYPES)

SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")  # sync, event number, timestamp (us), channel length, data length
SEAL_BYTES, SEAL_MAGIC = 65, b"HRS1"
SEAL = struct.Struct(">4sBIQQq")  # magic, role, pid, nonce, counter, sent_us (then the 32-byte code)
SEAL_ROLES = ("anonymous", "plant", "controller", "teleop", "operator", "force", "tool")
NULL_NOTE = "JSON has no NaN or infinity: a double that is NaN, +inf or -inf is null."


class BadInput(Exception):
    """One line naming what is wrong; the file is prepended where it is caught."""


def die(msg, code=1):
    print(f"{PROGRAM}: {msg}", file=sys.stderr)
    sys.exit(code)


# ---- the LCM types, from their .lcm files -----------------------------------------------------

PRIMITIVES = {
    "int8_t": {"type": "integer", "minimum": -2**7, "maximum": 2**7 - 1},
    "int16_t": {"type": "integer", "minimum": -2**15, "maximum": 2**15 - 1},
    "int32_t": {"type": "integer", "minimum": -2**31, "maximum": 2**31 - 1},
    "int64_t": {"type": "integer", "minimum": -2**63, "maximum": 2**63 - 1},
    "byte": {"type": "integer", "minimum": 0, "maximum": 255},
    "boolean": {"type": "boolean"},
    "float": {"type": ["number", "null"]},
    "double": {"type": ["number", "null"]},
    "string": {"type": "string"},
}
MEMBER = re.compile(r"^(const\s+)?([A-Za-z_][\w.]*)\s+(.*)$", re.S)
FIELD = re.compile(r"^([A-Za-z_]\w*)((?:\s*\[\s*\w+\s*\])*)$")


class Field:
    def __init__(self, name, type_name, dims, doc):
        self.name, self.type, self.dims, self.doc = name, type_name, dims, doc
        self.constants = []  # "NAME = value" of the constants named after the field (MODE_*: mode)


class Struct:
    def __init__(self, full_name, doc):
        self.name, self.doc, self.fields, self.constants = full_name, doc, [], []

    def field(self, name):
        return next((f for f in self.fields if f.name == name), None)


def parse_lcm(path):
    """The structs of one .lcm file: fields (type, dims: ints or length fields), constants and the
    comments beside them. It reads the subset of the LCM language the rig's types use: one
    statement may span lines; a comment block before a field or a struct documents it, a comment
    after a field (and the comment lines under it, in its column) too."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    package, structs, current = "", [], None
    doc, pending, pending_doc, last = [], "", [], None  # last: (the field, its comment's column)
    for number, line in enumerate(lines, 1):
        code, _, comment = line.partition("//")
        code, comment = code.strip(), comment.strip()
        if not code:
            if comment and last is not None and line.index("//") >= last[1]:
                last[0].doc = (last[0].doc + " " + comment).strip()  # a field's comment going on
            elif comment:
                doc.append(comment)
                last = None
            else:
                doc, last = [], None
            continue
        if code.startswith("package "):
            package = code[len("package "):].rstrip(";").strip()
            doc = []
        elif code.startswith("struct "):
            name = code.split()[1]
            current = Struct(f"{package}.{name}" if package else name, " ".join(doc))
            doc = []
        elif code == "{":
            continue
        elif code.startswith("}"):
            structs.append(current)
            current, last, doc = None, None, []
        elif current is not None:
            if not pending:
                pending_doc, doc = doc, []
            pending += " " + code
            if comment:
                pending_doc.append(comment)
            if not pending.rstrip().endswith(";"):
                continue
            statement, text, pending = pending.strip().rstrip(";").strip(), " ".join(pending_doc), ""
            m = MEMBER.match(statement)
            if not m:
                raise BadInput(f"{path}:{number}: cannot read '{statement}'")
            is_const, type_name, rest = m.groups()
            if is_const:
                for item in rest.split(","):
                    cname, _, value = item.partition("=")
                    current.constants.append((cname.strip(), value.strip(), comment))
                last = None
                continue
            fm = FIELD.match(rest.strip())
            if not fm:
                raise BadInput(f"{path}:{number}: cannot read the field '{rest.strip()}'")
            dims = [int(d) if d.isdigit() else d for d in re.findall(r"\[\s*(\w+)\s*\]", fm.group(2))]
            if "." not in type_name and type_name not in PRIMITIVES and package:
                type_name = f"{package}.{type_name}"
            fld = Field(fm.group(1), type_name, dims, text)
            current.fields.append(fld)
            last = (fld, line.index("//")) if comment else None
    for s in structs:
        for name, value, comment in s.constants:
            owner = next((f for f in s.fields if name.startswith(f.name.upper() + "_")), None)
            if owner is not None:
                owner.constants.append(f"{name} = {value}" + (f" ({comment})" if comment else ""))
    return structs


class TypeInfo:
    """One LCM type: its parsed struct, its lcm-gen Python class, its fingerprint."""

    def __init__(self, struct_def, cls):
        self.struct, self.cls, self.name = struct_def, cls, struct_def.name
        self.fingerprint = cls._get_packed_fingerprint()


def load_types():
    """Every type of lcmtypes/*.lcm with its Python class, by name. The .lcm files are the source
    of truth: a generated class whose fields differ (a stale build) is an error."""
    try:
        files = sorted(f for f in os.listdir(LCMTYPES) if f.endswith(".lcm"))
    except OSError as e:
        die(f"{LCMTYPES}: {e.strerror} (the rig's .lcm files)")
    types = {}
    for name in files:
        try:
            structs = parse_lcm(os.path.join(LCMTYPES, name))
        except BadInput as e:
            die(str(e))
        for s in structs:
            module, _, cls_name = s.name.rpartition(".")
            try:
                cls = getattr(importlib.import_module(f"{module}.{cls_name}"), cls_name)
            except (ImportError, AttributeError) as e:
                die(f"{TYPES}: no Python type {s.name} ({e}); run make")
            if list(cls.__slots__) != [f.name for f in s.fields]:
                die(f"{TYPES}: {s.name} has fields {list(cls.__slots__)}, {name} has "
                    f"{[f.name for f in s.fields]}: the generated types are stale; run make")
            types[s.name] = TypeInfo(s, cls)
    return types


def json_schema(info, types):
    """A JSON schema (draft 2020-12) for one LCM type: nested types inlined, array lengths and
    constants in the descriptions, `_seal` for the sender."""

    def field_schema(f):
        if f.type in PRIMITIVES:
            item = dict(PRIMITIVES[f.type])
        else:
            item = struct_schema(types[f.type].struct)
        if f.type == "byte" and f.dims:  # byte arrays (a code, a digest) as one hex string
            item, dims = {"type": "string", "contentEncoding": "base16"}, f.dims[:-1]
        else:
            dims = f.dims
        for d in reversed(dims):
            item = {"type": "array", "items": item}
            if isinstance(d, int):
                item["minItems"] = item["maxItems"] = d
            else:
                item["description"] = f"{d} entries"
        words = [f.doc] if f.doc else []
        if f.dims and not isinstance(f.dims[0], int):
            words.append(f"{f.dims[0]} entries")
        if f.constants:
            words.append("; ".join(f.constants))
        if words:
            item["description"] = ". ".join(words)
        return item

    def struct_schema(s):
        return {"type": "object", "title": s.name, "description": s.doc,
                "properties": {f.name: field_schema(f) for f in s.fields},
                "required": [f.name for f in s.fields]}

    schema = struct_schema(info.struct)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["description"] = f"{info.struct.doc} LCM type {info.name}. {NULL_NOTE}".strip()
    schema["properties"]["_seal"] = {
        "type": "object", "description": "who sent it (the seal the message ended in, lib/core/seal.h)",
        "properties": {"role": {"type": "string", "enum": list(SEAL_ROLES)}, "pid": {"type": "integer"},
                       "id": {"type": "string", "description": "the sender's random id, hex"},
                       "counter": {"type": "integer"}, "sent_us": {"type": "integer"}}}
    return schema


# ---- the log ----------------------------------------------------------------------------------

def read_events(path, partial):
    """(event number, timestamp us, channel, data, byte offset) of each event of an LCM log."""
    try:
        f = open(path, "rb")
    except OSError as e:
        raise BadInput(e.strerror)
    with f:
        at, count = 0, 0
        while True:
            head = f.read(HEADER.size)
            if not head:
                break
            if len(head) < HEADER.size:
                if count and partial:
                    warn_torn(path, at, count)
                    break
                raise BadInput(truncated(at, count) if count else f"{len(head)} bytes: not an LCM log")
            sync, number, stamp, clen, dlen = HEADER.unpack(head)
            if sync != SYNC:
                raise BadInput(f"no LCM sync word at byte {at}" +
                               (f", after event {count} (damaged)" if count else " (not an LCM log)"))
            body = f.read(clen + dlen)
            if len(body) < clen + dlen:
                if partial:
                    warn_torn(path, at, count)
                    break
                raise BadInput(truncated(at, count))
            try:
                channel = body[:clen].decode("utf-8")
            except UnicodeDecodeError:
                raise BadInput(f"event {number} at byte {at}: its channel name is not UTF-8 (damaged)")
            yield number, stamp, channel, body[clen:], at
            at += HEADER.size + clen + dlen
            count += 1
    if count == 0:
        raise BadInput("empty: no LCM events")


def truncated(at, count):
    return f"truncated: the event at byte {at} (after {count} whole events) is cut off (--partial exports those)"


def warn_torn(path, at, count):
    print(f"{PROGRAM}: {path}: warning: the last event (byte {at}) is cut off; exported the {count} before it",
          file=sys.stderr)


def open_seal(data):
    """(length of the encoding, the seal's fields or None)."""
    if len(data) >= 8 + SEAL_BYTES and data[len(data) - SEAL_BYTES:len(data) - SEAL_BYTES + 4] == SEAL_MAGIC:
        _, role, pid, nonce, counter, sent_us = SEAL.unpack_from(data, len(data) - SEAL_BYTES)
        return len(data) - SEAL_BYTES, {
            "role": SEAL_ROLES[role] if role < len(SEAL_ROLES) else f"role {role}",
            "pid": pid, "id": f"{nonce:016x}", "counter": counter, "sent_us": sent_us}
    return len(data), None


def decode(info, data, end):
    """The message, checking that the encoding ends where the seal begins (or at the end)."""
    buf = io.BytesIO(data[:end])
    try:
        msg = info.cls.decode(buf)
    except (struct.error, ValueError, UnicodeDecodeError, IndexError) as e:
        raise BadInput(f"does not decode as {info.name} ({e or 'short'})")
    if buf.tell() != end:
        raise BadInput(f"{end - buf.tell()} bytes after its {info.name} encoding that are not a seal")
    return msg


def to_json(value, f, types):
    """One field's value as JSON data: NaN and infinities null, byte arrays hex, nested objects."""

    def conv(v, depth):
        if depth < len(f.dims) - (1 if f.type == "byte" else 0):
            return [conv(x, depth + 1) for x in v]
        if f.type == "byte" and f.dims:
            return bytes(v).hex()
        if f.type in ("double", "float"):
            return v if math.isfinite(v) else None
        if f.type == "boolean":
            return bool(v)
        if f.type in types:
            return message_json(v, types[f.type], types)
        return v

    return conv(value, 0)


def message_json(msg, info, types):
    return {f.name: to_json(getattr(msg, f.name), f, types) for f in info.struct.fields}


# ---- CSV --------------------------------------------------------------------------------------

NAME_ARRAYS = ("name", "joint_name", "value_name")  # string arrays that name the entries of others


def flatten(msg, info, types, prefix, out):
    """(column key, text) of every field: a key is (path, index, length field, label); the
    header is made from the keys once the whole log is read (joint names may come later)."""
    s = info.struct
    labels = {}
    for f in s.fields:
        if f.type == "string" and len(f.dims) == 1 and isinstance(f.dims[0], str) and f.name in NAME_ARRAYS:
            names = getattr(msg, f.name)
            if all(names) and len(set(names)) == len(names):
                labels[f.dims[0]] = (f.name, names)
    for f in s.fields:
        value = getattr(msg, f.name)
        path = prefix + f.name
        if f.dims and f.type == "byte":
            out.append(((path, None, None, None), bytes(value).hex()))
        elif not f.dims:
            scalar(path, value, f, types, out)
        elif len(f.dims) == 1 and isinstance(f.dims[0], str) and f.dims[0] in labels and labels[f.dims[0]][0] == f.name:
            continue  # the names are in the header
        else:
            length = f.dims[0] if isinstance(f.dims[0], str) else None
            names = labels.get(length, (None, ()))[1]
            for i, v in enumerate(value):
                label = names[i] if i < len(names) else None
                if len(f.dims) > 1 or f.type in types:
                    flat_nested(f"{path}.{i}", v, Field(f.name, f.type, f.dims[1:], ""), types, out)
                else:
                    out.append(((path, i, length, label), text(v, f.type)))


def flat_nested(path, value, f, types, out):
    if not f.dims:
        scalar(path, value, f, types, out)
        return
    for i, v in enumerate(value):
        flat_nested(f"{path}.{i}", v, Field(f.name, f.type, f.dims[1:], ""), types, out)


def scalar(path, value, f, types, out):
    if f.type in types:
        flatten(value, types[f.type], types, path + ".", out)
    else:
        out.append(((path, None, None, None), text(value, f.type)))


def text(v, type_name):
    if type_name in ("double", "float"):
        return repr(float(v))  # shortest that reads back bit for bit; nan, inf, -inf
    if type_name == "boolean":
        return "1" if v else "0"
    return str(v)


class CsvChannel:
    """One channel's rows, written to a temporary body file as they come; the header (and, where
    the columns changed within the channel, the rows mapped onto the union of them) at the end."""

    def __init__(self, folder):
        self.file = tempfile.TemporaryFile("w+", newline="", encoding="utf-8", dir=folder)
        self.writer = csv.writer(self.file, lineterminator="\n")
        self.shapes, self.segments, self.rows = {}, [], 0  # shape -> index; (first row, shape index)

    def add(self, log_us, cells):
        shape = tuple(k for k, _ in cells)
        index = self.shapes.setdefault(shape, len(self.shapes))
        if not self.segments or self.segments[-1][1] != index:
            self.segments.append((self.rows, index))
        self.writer.writerow([log_us] + [v for _, v in cells])
        self.rows += 1

    def finish(self, path, joint_names):
        shapes = list(self.shapes)
        columns = list(dict.fromkeys(k for shape in shapes for k in shape))
        header = ["log_time_us"] + unique(column_name(k, joint_names) for k in columns)
        self.file.seek(0)
        with open(path, "w", newline="", encoding="utf-8") as out:
            out.write(",".join(csv_cell(h) for h in header) + "\n")
            if len(shapes) == 1:
                shutil.copyfileobj(self.file, out)
            else:
                where = {k: i for i, k in enumerate(columns)}
                maps = [[where[k] for k in shape] for shape in shapes]
                bounds = [s for s, _ in self.segments[1:]] + [self.rows]
                writer, seg = csv.writer(out, lineterminator="\n"), 0
                for row_number, row in enumerate(csv.reader(self.file)):
                    while row_number >= bounds[seg]:
                        seg += 1
                    cells = [""] * len(columns)
                    for i, v in zip(maps[self.segments[seg][1]], row[1:]):
                        cells[i] = v
                    writer.writerow([row[0]] + cells)
        self.file.close()


def column_name(key, joint_names):
    path, index, length, label = key
    if index is None:
        return path
    base, _, field = path.rpartition(".")
    base = base + "." if base else ""
    if label is None and length == "num_joints" and index < len(joint_names):
        label = joint_names[index]
    return f"{base}{label}.{field}" if label else f"{path}.{index}"


def unique(names):
    seen, out = {}, []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}#{seen[n]}")
    return out


def csv_cell(s):
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow([s])
    return buf.getvalue()


def file_name(channel, taken):
    base = re.sub(r"[^A-Za-z0-9_.-]", "_", channel) or "_"
    name, n = base, 1
    while name.lower() in taken:
        n += 1
        name = f"{base}.{n}"
    taken.add(name.lower())
    return name + ".csv"


# ---- the export -------------------------------------------------------------------------------

def export(log, types, mcap_path, csv_dir, partial):
    by_fingerprint = {t.fingerprint: t for t in types.values()}
    writer = schemas = None
    outputs = []  # temporary paths to remove on failure
    try:
        if mcap_path:
            from mcap.writer import Writer

            tmp_mcap = temp_beside(mcap_path, outputs)
            mcap_file = open(tmp_mcap, "wb")
            writer = Writer(mcap_file)
            writer.start(profile="", library="hilrig rig-export")
            schemas, topics = {}, {}
        if csv_dir:
            tmp_csv = tempfile.mkdtemp(prefix=f".{os.path.basename(os.path.abspath(csv_dir))}.", suffix=".tmp",
                                       dir=os.path.dirname(os.path.abspath(csv_dir)))
            outputs.append(tmp_csv)
            tables = {}
        counts, skipped, joint_names = {}, {}, None
        for number, stamp, channel, data, at in read_events(log, partial):
            info = by_fingerprint.get(data[:8])
            if info is None:
                skipped[channel] = skipped.get(channel, 0) + 1
                continue
            end, seal = open_seal(data)
            try:
                msg = decode(info, data, end)
            except BadInput as e:
                raise BadInput(f"event {number} ({channel}, byte {at}): {e}")
            counts[channel] = counts.get(channel, 0) + 1
            if joint_names is None and info.struct.field("joint_name") and info.struct.field("num_joints"):
                joint_names = list(msg.joint_name)
            if writer:
                if channel not in topics:
                    if info.name not in schemas:
                        schemas[info.name] = writer.register_schema(
                            info.name, "jsonschema", json.dumps(json_schema(info, types)).encode())
                    topics[channel] = writer.register_channel(channel, "json", schemas[info.name],
                                                              {"lcm_type": info.name})
                body = message_json(msg, info, types)
                if seal:
                    body["_seal"] = seal
                utime = getattr(msg, "utime", None)
                log_ns = stamp * 1000
                publish_ns = utime * 1000 if isinstance(utime, int) and utime >= 0 else log_ns
                seq = getattr(msg, "seq", counts[channel] - 1)
                writer.add_message(topics[channel], log_time=log_ns, publish_time=publish_ns,
                                   sequence=seq & 0xFFFFFFFF,
                                   data=json.dumps(body, separators=(",", ":"), allow_nan=False).encode())
            if csv_dir:
                if channel not in tables:
                    tables[channel] = CsvChannel(tmp_csv)
                cells = []
                flatten(msg, info, types, "", cells)
                if seal:
                    cells += [((f"_seal.{k}", None, None, None), str(v)) for k, v in seal.items()]
                tables[channel].add(stamp, cells)
        if not counts:
            raise BadInput(f"none of its {sum(skipped.values())} events is of a rig type (lcmtypes/)")
        if writer:
            writer.add_metadata("hilrig", {"source": os.path.abspath(log), "channels": json.dumps(counts),
                                           "skipped": json.dumps(skipped)})
            writer.finish()
            mcap_file.close()
            os.chmod(tmp_mcap, umask_mode(0o666))
            os.replace(tmp_mcap, mcap_path)
            outputs.remove(tmp_mcap)
        if csv_dir:
            taken = set()
            for channel, table in tables.items():
                table.finish(os.path.join(tmp_csv, file_name(channel, taken)), joint_names or [])
            commit_folder(tmp_csv, csv_dir)
            outputs.remove(tmp_csv)
        return counts, skipped
    finally:
        for path in outputs:
            shutil.rmtree(path, ignore_errors=True) if os.path.isdir(path) else remove(path)


def temp_beside(path, outputs):
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=folder)
    os.close(fd)
    outputs.append(tmp)
    return tmp


def umask_mode(mode):
    """mode as open() and mkdir() give it under the process's umask (mkstemp and mkdtemp do not)."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def commit_folder(tmp, final):
    """The finished CSV folder under its name: renamed when new, else its files moved into it."""
    os.chmod(tmp, umask_mode(0o777))
    if not os.path.exists(final):
        os.rename(tmp, final)
        return
    for name in os.listdir(tmp):
        os.replace(os.path.join(tmp, name), os.path.join(final, name))
    os.rmdir(tmp)


def remove(path):
    try:
        os.remove(path)
    except OSError:
        pass


def main():
    p = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", metavar="RUN", help="a run folder (its log.lcm) or an LCM log file")
    p.add_argument("--mcap", metavar="FILE", help="write an MCAP file (JSON messages, JSON schemas)")
    p.add_argument("--csv", metavar="DIR", help="write one CSV per channel into DIR")
    p.add_argument("--partial", action="store_true", help="export the whole events of a log whose last is cut off")
    args = p.parse_args()
    if not args.mcap and not args.csv:
        p.error("nothing to write: give --mcap FILE and/or --csv DIR")
    if args.mcap:
        if importlib.util.find_spec("mcap") is None:
            # build/bin/rig-export runs with the system's python3: the project's venv has mcap
            if VENV_PYTHON and os.access(VENV_PYTHON, os.X_OK) and os.path.realpath(sys.executable) != \
                    os.path.realpath(VENV_PYTHON) and not os.environ.get("RIG_EXPORT_REEXEC"):
                os.environ["RIG_EXPORT_REEXEC"] = "1"
                os.execv(VENV_PYTHON, [VENV_PYTHON, os.path.realpath(__file__)] + sys.argv[1:])
            die("--mcap needs the Python package mcap (scripts/install-deps.sh puts it in build/venv; "
                "or pip install mcap==1.6.0)", 2)
    for out in (args.mcap, args.csv):
        folder = os.path.dirname(os.path.abspath(out)) if out else None
        if folder and not os.path.isdir(folder):
            die(f"{out}: no folder {folder} to write it in", 2)
    if args.csv and os.path.exists(args.csv) and not os.path.isdir(args.csv):
        die(f"{args.csv}: exists and is not a folder", 2)

    log = args.run
    if os.path.isdir(log):
        log = os.path.join(log, "log.lcm")
        if not os.path.exists(log):
            die(f"{args.run}: a folder without log.lcm (not a run folder of scripts/launch.sh --out)")
    types = load_types()
    try:
        counts, skipped = export(log, types, args.mcap, args.csv, args.partial)
    except BadInput as e:
        die(f"{log}: {e}")
    except OSError as e:
        die(f"{e.filename or log}: {e.strerror}")
    for channel, n in sorted(skipped.items()):
        print(f"{PROGRAM}: {log}: skipped {n} events on {channel} (not of a rig type)", file=sys.stderr)
    total = sum(counts.values())
    wrote = " and ".join(x for x in (args.mcap, args.csv) if x)
    print(f"{PROGRAM}: {total} messages on {len(counts)} channels of {log} -> {wrote}")


if __name__ == "__main__":
    main()
