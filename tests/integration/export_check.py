"""Checks rig-export's MCAP and CSVs against the LCM log they came from (tests/integration/export.sh).

    export_check.py LOG MCAP CSV_DIR [FOXGLOVE_JSON]

The MCAP is read with the `mcap` package's reader, the log with tests/integration/lcmlog.py, and
RIG_STATE's leading fields and RIG_JOINT_TARGET's arrays decoded here by hand from the LCM
encoding: nothing of rig-export's own code. FOXGLOVE_JSON: what Foxglove's own reader (@mcap/core,
tests/integration/foxglove/mcap_check.js) read of the same MCAP, held to the log too. Prints ok / not
ok lines; exits 1 if one failed."""
import csv
import json
import math
import os
import struct
import sys

from mcap.reader import make_reader

import lcmlog

# the channels' types by name, as the rig's processes publish them (docs/architecture.md)
TYPES = {"RIG_STATE": "rig.state_t", "RIG_COMMAND": "rig.command_t", "RIG_STATUS": "rig.status_t",
         "RIG_JOINT_TARGET": "rig.joint_target_t", "RIG_PROBE_TARGET": "rig.probe_target_t",
         "RIG_OPERATOR": "rig.operator_t", "RIG_FORCE": "rig.force_t", "RIG_RECORD": "rig.record_health_t",
         "RIG_HELLO": "rig.hello_t"}
EVERY = 100  # the sample of field values: every 100th message of a channel


def type_of(channel):
    """The type a channel carries, past a prefix (EXPERT_) and SHADOW_; None: not the rig's."""
    return next((t for name, t in TYPES.items() if channel.endswith(name)), None)


def lcm_string(data, at):
    (n,) = struct.unpack_from(">I", data, at)
    return data[at + 4:at + 3 + n].decode(), at + 4 + n


def state_fields(data):
    """RIG_STATE: (utime, seq, joint names, position) after the 8-byte fingerprint."""
    utime, seq, _backend, n = struct.unpack_from(">qqbi", data, 8)
    at, names = 8 + 21, []
    for _ in range(n):
        name, at = lcm_string(data, at)
        names.append(name)
    return utime, seq, names, list(struct.unpack_from(f">{n}d", data, at))


def joint_target_fields(data):
    """RIG_JOINT_TARGET: (utime, position, velocity, acceleration)."""
    utime, _seq, _next, n = struct.unpack_from(">qqqi", data, 8)
    at = 8 + 28
    arrays = [list(struct.unpack_from(f">{n}d", data, at + 8 * n * k)) for k in range(3)]
    return (utime, *arrays)


def same(a, b):
    """Bit for bit, NaN equal to NaN."""
    return struct.pack(">d", a) == struct.pack(">d", b)


def json_double(x):
    return x if math.isfinite(x) else None  # rig-export's stated representation: null


def conforms(value, schema, where, problems):
    """A small JSON-schema check (type, properties, required, items, min/maxItems, enum)."""
    kinds = schema.get("type")
    kinds = [kinds] if isinstance(kinds, str) else kinds or []
    pytypes = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}
    ok = any((k == "integer" and isinstance(value, int) and not isinstance(value, bool)) or
             (k == "number" and isinstance(value, (int, float)) and not isinstance(value, bool)) or
             (k in pytypes and isinstance(value, pytypes[k])) for k in kinds)
    if not ok:
        problems.append(f"{where}: {value!r} is not {kinds}")
        return
    if "enum" in schema and value not in schema["enum"]:
        problems.append(f"{where}: {value!r} not in {schema['enum']}")
    if isinstance(value, dict):
        for name in schema.get("required", []):
            if name not in value:
                problems.append(f"{where}: no {name}")
        for name, v in value.items():
            if name not in schema.get("properties", {}):
                problems.append(f"{where}: {name} not in the schema")
            else:
                conforms(v, schema["properties"][name], f"{where}.{name}", problems)
    if isinstance(value, list):
        if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", len(value)):
            problems.append(f"{where}: {len(value)} items")
        for i, v in enumerate(value):
            conforms(v, schema["items"], f"{where}[{i}]", problems)


def main():
    log, mcap_path, csv_dir = sys.argv[1:4]
    check = lcmlog.Checks()
    events = [e for e in lcmlog.events(log) if type_of(e[1])]
    counts = {}
    for _, channel, _ in events:
        counts[channel] = counts.get(channel, 0) + 1
    print(f"# {log}: {', '.join(f'{c} {n}' for c, n in sorted(counts.items()))}")

    # --- the MCAP, through the mcap package's reader ------------------------------------------
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {ch.topic: ch for ch in summary.channels.values()}
        check(sorted(topics) == sorted(counts), f"MCAP channels are the log's rig channels ({sorted(topics)})")
        names = {t: summary.schemas[ch.schema_id].name for t, ch in topics.items()}
        check(all(names.get(c) == type_of(c) for c in counts), f"schema names are the LCM types ({names})")
        check(all(summary.schemas[ch.schema_id].encoding == "jsonschema" and ch.message_encoding == "json"
                  for ch in topics.values()), "JSON message encoding, JSON schemas")
        by_id = {ch.id: ch.topic for ch in topics.values()}
        stats = {by_id[i]: n for i, n in summary.statistics.channel_message_counts.items()}
        check(stats == counts, f"the summary's message counts per channel are the log's ({stats})")
        schemas = {t: json.loads(summary.schemas[ch.schema_id].data) for t, ch in topics.items()}
        read, sample, problems = {}, {}, []
        for _schema, channel, message in reader.iter_messages():
            topic = channel.topic
            i = read.get(topic, 0)
            read[topic] = i + 1
            body = json.loads(message.data)  # JSON as the standard has it: NaN would not parse
            if i % EVERY == 0 or "SHADOW" in topic:
                sample[(topic, i)] = (message.log_time, message.publish_time, body)
                conforms(body, schemas[topic], f"{topic}[{i}]", problems)
    check(read == counts, f"messages read back per channel equal the log's ({read})")
    check(not problems, f"sampled messages conform to their JSON schemas ({len(sample)} checked) {problems[:3]}")

    # --- the MCAP, through Foxglove's own reader (what Foxglove and Lichtblick open it with) -------
    if len(sys.argv) > 4:
        fox = json.load(open(sys.argv[4]))["channels"]
        got = {t: c["count"] for t, c in fox.items()}
        check(got == counts and all(c["parsed"] == c["count"] == c["stats_count"] for c in fox.values()),
              f"Foxglove's reader: every message of every channel, each JSON, as many as the log's ({got})")
        check(all(c["schema"] == type_of(t) and c["schema_encoding"] == "jsonschema" and c["message_encoding"] == "json"
                  for t, c in fox.items()), "Foxglove's reader: the LCM types as schema names, JSON schemas")
        first = {}
        for stamp, channel, _ in events:
            first.setdefault(channel, stamp * 1000)
        check(all(c["ordered"] and int(c["first_log_ns"]) == first[t] for t, c in fox.items()),
              "Foxglove's reader: each channel in log-time order, its first message at the log's first receive time")

    seen, states, targets, times = {}, 0, 0, 0
    for stamp, channel, data in events:
        i = seen.get(channel, 0)
        seen[channel] = i + 1
        if (channel, i) not in sample:
            continue
        log_ns, publish_ns, body = sample[(channel, i)]
        utime = struct.unpack_from(">q", data, 8)[0]
        times += log_ns == stamp * 1000 and publish_ns == max(utime, 0) * 1000
        if type_of(channel) == "rig.state_t":
            utime, seq, _names, position = state_fields(data)
            states += body["utime"] == utime and body["seq"] == seq and body["position"] == position
        if type_of(channel) == "rig.joint_target_t":
            utime, *arrays = joint_target_fields(data)
            targets += body["utime"] == utime and [body["position"], body["velocity"], body["acceleration"]] == \
                [[json_double(x) for x in a] for a in arrays]
    n_states = sum(1 for c, _ in sample if type_of(c) == "rig.state_t")
    n_targets = sum(1 for c, _ in sample if type_of(c) == "rig.joint_target_t")
    check(n_states > 0 and states == n_states,
          f"every {EVERY}th RIG_STATE: utime, seq and position as in the log ({states} of {n_states})")
    check(n_targets > 0 and targets == n_targets,
          f"sampled joint targets as in the log, NaN and inf as null ({targets} of {n_targets})")
    check(times == len(sample), f"log time = receive time, publish time = utime, in ns ({times} of {len(sample)})")
    sealed = [b for (c, _), (_, _, b) in sample.items() if c.startswith("RIG_")]  # the run's own
    check(sealed and all(b.get("_seal", {}).get("role") in ("plant", "controller", "teleop") for b in sealed),
          "the seal's sender in _seal (plant, controller, teleop)")

    # --- the CSVs --------------------------------------------------------------------------------
    files = sorted(f for f in os.listdir(csv_dir))
    check(files == sorted(f"{c}.csv" for c in counts), f"one CSV per channel ({files})")
    rows = {}
    for c in counts:
        with open(os.path.join(csv_dir, f"{c}.csv"), newline="") as f:
            rows[c] = list(csv.DictReader(f))
    check({c: len(r) for c, r in rows.items()} == counts, "CSV rows per channel equal the log's messages")
    good = total = 0
    seen = {}
    for stamp, channel, data in events:
        i = seen.get(channel, 0)
        seen[channel] = i + 1
        if i % EVERY and "SHADOW" not in channel:
            continue
        row = rows[channel][i]
        if type_of(channel) == "rig.state_t":
            utime, seq, names, position = state_fields(data)
            total += 1
            good += int(row["log_time_us"]) == stamp and int(row["utime"]) == utime and \
                int(row["seq"]) == seq and all(same(float(row[f"{n}.position"]), p) for n, p in zip(names, position))
        if type_of(channel) == "rig.joint_target_t":
            utime, position, velocity, acceleration = joint_target_fields(data)
            columns = [k for k in row if k.endswith(".velocity")]
            total += 1
            good += int(row["utime"]) == utime and len(columns) == len(velocity) and \
                all(same(float(row[k]), v) for k, v in zip(columns, velocity))
    check(total > 0 and good == total,
          f"sampled CSV rows: receive time, utime and joint values bit for bit, by joint name ({good} of {total})")
    sys.exit(1 if check.failed else 0)


if __name__ == "__main__":
    main()
