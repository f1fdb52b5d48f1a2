#!/usr/bin/env python3
"""Independent check of a sypka MCAP file with the PyPI readers (mcap, mcap-protobuf-support).

Usage:
    python3 tools/validate_mcap.py FILE.mcap [--require-topic T ...]
    python3 tools/validate_mcap.py --stream FILE.mcap [--require-topic T ...]

Default (indexed) mode, for a finished file:
  * opens it with make_reader(validate_crcs=True) and the protobuf + JSON decoders;
  * reads the summary; a file without footer/summary (truncated, or the writer was never
    closed) is a FAIL (use --stream to see what can be recovered from it);
  * checks the footer's summary CRC, and reads the whole data section linearly once with CRC
    validation of every chunk and of the DataEnd data-section CRC;
  * decodes EVERY message through the summary's chunk index (protobuf and json);
  * cross-checks message counts: summary statistics == linear pass == decoded;
  * prints one line per channel: `topic | schema name | message count`;
  * checks each --require-topic exists and has >= 1 message;
  * checks /particles/state (foxglove.PointCloud): float64 fields x y z vx vy vz wx wy wz radius
    and uint32 fields id and material, inside point_stride, and len(data) == point_stride * count;
  * checks every json channel's jsonschema is a JSON object with "properties" (Foxglove Studio
    rejects the channel otherwise), and that /stats declares the keys below;
  * checks /stats (json): keys time, kinetic_energy, rotational_energy, particles, contacts,
    max_overlap_ratio with finite numeric values.

--stream mode, for a truncated/unfinished file (no footer): reads records linearly with
mcap.stream_reader.StreamReader until the data runs out, decodes and checks the messages it
recovered, and reports how many. It passes if at least one message was recovered and all
recovered messages are valid.

Exit status: 0 when every check passes; 1 with one or more `FAIL: ...` lines otherwise;
2 for bad command-line arguments.
"""

import argparse
import json
import math
import os
import struct
import sys
import zlib
from collections import Counter, OrderedDict

POINTCLOUD_TOPIC = "/particles/state"
POINTCLOUD_SCHEMA = "foxglove.PointCloud"
STATS_TOPIC = "/stats"
STATS_KEYS = ("time", "kinetic_energy", "rotational_energy", "particles", "contacts", "max_overlap_ratio")
STATS_INT_KEYS = ("particles", "contacts")

# foxglove.PackedElementField.NumericType
UINT8, INT8, UINT16, INT16, UINT32, INT32, FLOAT32, FLOAT64 = 1, 2, 3, 4, 5, 6, 7, 8
NUMERIC_TYPES = {  # value: (name, struct code, size)
    UINT8: ("UINT8", "B", 1), INT8: ("INT8", "b", 1), UINT16: ("UINT16", "H", 2),
    INT16: ("INT16", "h", 2), UINT32: ("UINT32", "I", 4), INT32: ("INT32", "i", 4),
    FLOAT32: ("FLOAT32", "f", 4), FLOAT64: ("FLOAT64", "d", 8),
}
POINTCLOUD_FIELDS = OrderedDict(
    [(n, FLOAT64) for n in ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius")] + [("id", UINT32), ("material", UINT32)]
)

MAX_FAILS_PER_CHECK = 5  # detailed FAIL lines per check before only counting

MCAP_MAGIC = b"\x89MCAP0\r\n"
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, summary_offset_start, summary_crc

try:
    from mcap.decoder import DecoderFactory as McapDecoderFactory
    from mcap.reader import make_reader
    from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
    from mcap.exceptions import RecordLengthLimitExceeded
    from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
    from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
except ImportError as e:  # pragma: no cover - environment problem
    print(f"FAIL: cannot import the PyPI MCAP readers ({e}); run tools/setup_python.sh and use its python")
    sys.exit(1)


class JsonDecoderFactory(McapDecoderFactory):
    """Decodes channels with message_encoding "json" (any schema, or none)."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding != "json":
            return None
        return lambda data: json.loads(data)


def decoder_factories():
    return [ProtobufDecoderFactory(), JsonDecoderFactory()]


class Checker:
    """Collects failures and per-channel statistics while messages stream past."""

    def __init__(self):
        self.fails = []
        self.fail_counts = Counter()
        self.channels = OrderedDict()  # channel id -> (topic, schema name, message_encoding)
        self.counts = Counter()  # channel id -> decoded message count
        self.min_time = None
        self.max_time = None
        self.pc_points = 0
        self.pc_max_points = 0
        self.stats_last = None
        self.stats_prev_time = None

    # -- reporting -------------------------------------------------------------------------
    def fail(self, msg, key=None):
        key = key or msg
        self.fail_counts[key] += 1
        if self.fail_counts[key] <= MAX_FAILS_PER_CHECK:
            self.fails.append(msg)
        elif self.fail_counts[key] == MAX_FAILS_PER_CHECK + 1:
            self.fails.append(f"(further '{key}' failures not shown)")

    def fail_total(self):
        return sum(self.fail_counts.values())

    # -- channels / messages ---------------------------------------------------------------
    def add_channel(self, channel, schema):
        name = schema.name if schema is not None else "(no schema)"
        if channel.id not in self.channels:
            self.channels[channel.id] = (channel.topic, name, channel.message_encoding)
            if channel.message_encoding == "json" and schema is not None and schema.encoding == "jsonschema":
                self.check_jsonschema(channel, schema)

    def check_jsonschema(self, channel, schema):
        """Foxglove Studio 1.48 reads a json channel's jsonschema and needs a "properties" object:
        {"type": "object"} alone makes it report 'Error in topic ...: Cannot convert undefined or
        null to object' and drop the channel (seen in the viewer harness)."""
        where = f"{channel.topic}: jsonschema {schema.name!r}"
        try:
            js = json.loads(bytes(schema.data))
        except Exception as e:
            self.fail(f"{where} is not valid JSON ({describe(e)})")
            return
        props = js.get("properties") if isinstance(js, dict) else None
        if not isinstance(props, dict):
            self.fail(f"{where} has no \"properties\" object; Foxglove Studio rejects such a channel "
                      f"(\"Cannot convert undefined or null to object\")")
            return
        # Nested objects too, in properties and array items (a /scenario schema whose
        # "scenario" was {"type": "object"} alone made Studio drop the whole file's playback).
        def bare_objects(node, path):
            if not isinstance(node, dict):
                return []
            found = []
            if node.get("type") == "object" and not isinstance(node.get("properties"), dict):
                found.append(path or "(top)")
            for k, sub in (node.get("properties") or {}).items():
                found += bare_objects(sub, f"{path}.{k}")
            if "items" in node:
                found += bare_objects(node["items"], f"{path}[]")
            return found
        for path in bare_objects(js, ""):
            self.fail(f"{where}: the object at {path} has no \"properties\"; Foxglove Studio rejects the channel")
        if channel.topic == STATS_TOPIC:
            undeclared = [k for k in STATS_KEYS if k not in props]
            if undeclared:
                self.fail(f"{where} does not declare {undeclared} in \"properties\"")

    def on_message(self, schema, channel, message, decoded):
        self.add_channel(channel, schema)
        self.counts[channel.id] += 1
        t = message.log_time
        self.min_time = t if self.min_time is None else min(self.min_time, t)
        self.max_time = t if self.max_time is None else max(self.max_time, t)
        if channel.topic == POINTCLOUD_TOPIC:
            self.check_pointcloud(schema, channel, message, decoded)
        elif channel.topic == STATS_TOPIC:
            self.check_stats(channel, message, decoded)

    def check_pointcloud(self, schema, channel, message, pc):
        where = f"{POINTCLOUD_TOPIC} message at log_time {message.log_time}"
        sname = schema.name if schema is not None else None
        if sname != POINTCLOUD_SCHEMA or channel.message_encoding != "protobuf":
            self.fail(f"{POINTCLOUD_TOPIC}: schema {sname!r} / encoding {channel.message_encoding!r}, "
                      f"expected {POINTCLOUD_SCHEMA!r} / 'protobuf'", key="pc-schema")
            return
        stride = pc.point_stride
        data = bytes(pc.data)
        fields = {}
        for f in pc.fields:
            if f.name in fields:
                self.fail(f"{where}: field {f.name!r} appears twice", key="pc-dup")
            fields[f.name] = f
        ok = True
        layout = []
        for name, want in POINTCLOUD_FIELDS.items():
            f = fields.get(name)
            if f is None:
                self.fail(f"{where}: missing field {name!r} (has {sorted(fields)})", key="pc-missing")
                ok = False
                continue
            if f.type != want:
                got = NUMERIC_TYPES.get(f.type, (f"type {f.type}",))[0]
                self.fail(f"{where}: field {name!r} is {got}, expected {NUMERIC_TYPES[want][0]}", key="pc-type")
                ok = False
                continue
            size = NUMERIC_TYPES[want][2]
            if f.offset + size > stride:
                self.fail(f"{where}: field {name!r} at offset {f.offset} (+{size} B) overruns "
                          f"point_stride {stride}", key="pc-offset")
                ok = False
                continue
            layout.append((f.offset, size, name, NUMERIC_TYPES[want][1]))
        layout.sort()
        for (o1, s1, n1, _), (o2, _, n2, _) in zip(layout, layout[1:]):
            if o1 + s1 > o2:
                self.fail(f"{where}: fields {n1!r} and {n2!r} overlap", key="pc-overlap")
                ok = False
        if stride <= 0:
            self.fail(f"{where}: point_stride is {stride}", key="pc-stride")
            return
        count = len(data) // stride
        if stride * count != len(data):
            self.fail(f"{where}: len(data) {len(data)} is not point_stride {stride} * count "
                      f"(remainder {len(data) % stride})", key="pc-len")
            return
        self.pc_points += count
        self.pc_max_points = max(self.pc_max_points, count)
        if not ok or count == 0:
            return
        # Decode all points with one struct covering the record, padding the gaps.
        fmt, pos, names = "<", 0, []
        for off, size, name, code in layout:
            fmt += "x" * (off - pos) + code
            pos = off + size
            names.append(name)
        fmt += "x" * (stride - pos)
        ids = set()
        for rec in struct.iter_unpack(fmt, data):
            v = dict(zip(names, rec))
            bad = [n for n in names if n != "id" and not math.isfinite(v[n])]
            if bad:
                self.fail(f"{where}: particle id {v['id']} has non-finite {', '.join(bad)}", key="pc-finite")
            if not v["radius"] > 0:
                self.fail(f"{where}: particle id {v['id']} has radius {v['radius']}", key="pc-radius")
            if v["id"] in ids:
                self.fail(f"{where}: particle id {v['id']} appears twice", key="pc-id-dup")
            ids.add(v["id"])

    def check_stats(self, channel, message, s):
        where = f"{STATS_TOPIC} message at log_time {message.log_time}"
        if channel.message_encoding != "json":
            self.fail(f"{STATS_TOPIC}: message_encoding {channel.message_encoding!r}, expected 'json'",
                      key="stats-enc")
            return
        if not isinstance(s, dict):
            self.fail(f"{where}: decoded to {type(s).__name__}, expected a JSON object", key="stats-type")
            return
        missing = [k for k in STATS_KEYS if k not in s]
        if missing:
            self.fail(f"{where}: missing keys {missing} (has {sorted(s)})", key="stats-keys")
            return
        for k in STATS_KEYS:
            v = s[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(f"{where}: {k} = {v!r} is not a finite number", key="stats-num")
            elif k in STATS_INT_KEYS and (v < 0 or v != int(v)):
                self.fail(f"{where}: {k} = {v!r} is not a non-negative integer", key="stats-int")
        t = s["time"]
        if isinstance(t, (int, float)) and self.stats_prev_time is not None and t < self.stats_prev_time:
            self.fail(f"{where}: time {t} goes backwards (previous {self.stats_prev_time})", key="stats-time")
        if isinstance(t, (int, float)):
            self.stats_prev_time = t
        self.stats_last = s

    # -- final checks ----------------------------------------------------------------------
    def topic_counts(self):
        out = OrderedDict()
        for cid, (topic, _, _) in self.channels.items():
            out[topic] = out.get(topic, 0) + self.counts[cid]
        return out

    def print_channels(self):
        for cid, (topic, schema_name, _) in sorted(self.channels.items(), key=lambda kv: kv[1][0]):
            print(f"{topic} | {schema_name} | {self.counts[cid]}")

    def finish(self, required):
        counts = self.topic_counts()
        for t in required:
            if t not in counts:
                self.fail(f"required topic {t} is missing (topics: {', '.join(counts) or 'none'})")
            elif counts[t] == 0:
                self.fail(f"required topic {t} has no messages")
        if self.min_time is not None:
            print(f"log time: {self.min_time / 1e9:.6f} .. {self.max_time / 1e9:.6f} s")
            if self.min_time > 1e9 * 86400 * 365:
                print("WARN: log times look like wall-clock time, not simulated time "
                      "(use log_with_time / log_with_meta with the simulated time)")
        if counts.get(POINTCLOUD_TOPIC):
            print(f"{POINTCLOUD_TOPIC}: {counts[POINTCLOUD_TOPIC]} clouds, {self.pc_points} points "
                  f"(max {self.pc_max_points} per cloud)")
        if self.stats_last is not None:
            print(f"{STATS_TOPIC} last: " + json.dumps({k: self.stats_last.get(k) for k in STATS_KEYS}))


def fail_exit(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def describe(e):
    text = str(e) or ("unexpected end of file" if type(e).__name__ == "EndOfFile" else "")
    return f"{type(e).__name__}: {text}" if text else type(e).__name__


def check_summary_crc(path, size):
    """Validates the footer's summary_crc (the PyPI SeekingReader does not). Returns (error or None, summary_crc)."""
    with open(path, "rb") as f:
        f.seek(size - len(MCAP_MAGIC) - FOOTER_RECORD_SIZE)
        rec = f.read(FOOTER_RECORD_SIZE)
        magic = f.read(len(MCAP_MAGIC))
        if magic != MCAP_MAGIC:
            return "file does not end with the MCAP magic (truncated or unfinished file)", 0
        opcode, length, summary_start, summary_offset_start, summary_crc = struct.unpack("<BQQQI", rec)
        if opcode != 0x02 or length != 20:
            return f"no Footer record before the trailing magic (opcode {opcode:#x}, length {length})", 0
        if summary_crc == 0 or summary_start == 0:
            return None, 0
        f.seek(summary_start)
        crc_end = size - len(MCAP_MAGIC) - 4  # up to and including summary_offset_start
        if not 0 < summary_start <= crc_end:
            return f"footer summary_start {summary_start} is outside the file", 0
        crc = zlib.crc32(f.read(crc_end - summary_start)) & 0xFFFFFFFF
        if crc != summary_crc:
            return f"summary CRC mismatch: footer says {summary_crc:#010x}, computed {crc:#010x}", 0
    return None, summary_crc


def linear_pass(path):
    """Reads the whole file linearly, validating every chunk CRC and the DataEnd data-section CRC.
    Returns (messages per channel id, number of chunks, the DataEnd record or None)."""
    per_channel = Counter()
    chunks = 0
    data_end = None
    with open(path, "rb") as f:
        for rec in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                chunks += 1
                for inner in breakup_chunk(rec, validate_crc=True):
                    if isinstance(inner, Message):
                        per_channel[inner.channel_id] += 1
            elif isinstance(rec, Message):
                per_channel[rec.channel_id] += 1
            elif isinstance(rec, DataEnd):
                data_end = rec
    return per_channel, chunks, data_end


def run_indexed(path, required):
    size = os.path.getsize(path)
    chk = Checker()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=decoder_factories())
        try:
            header = reader.get_header()
        except Exception as e:
            fail_exit(f"cannot read the MCAP header of {path}: {describe(e)}")
        print(f"file: {path} ({size} bytes)")
        print(f"header: profile {header.profile!r}, library {header.library!r}")
        try:
            summary = reader.get_summary()
        except Exception as e:
            fail_exit(f"no readable summary/footer in {path} ({describe(e)}); the file is truncated or "
                      f"its writer was not closed; try --stream to see what can be recovered")
        if summary is None:
            fail_exit(f"{path} has a footer but no summary section (written without a summary/index); "
                      f"try --stream")
        err, summary_crc = check_summary_crc(path, size)
        if err:
            fail_exit(f"{path}: {err}")
        stats = summary.statistics
        compressions = Counter(ci.compression or "none" for ci in summary.chunk_indexes)
        print(f"summary: {len(summary.channels)} channels, {len(summary.schemas)} schemas, "
              f"{len(summary.chunk_indexes)} chunks ({', '.join(f'{n} {c}' for c, n in compressions.items()) or 'none'}), "
              f"{stats.message_count if stats else '?'} messages")
        for cid, channel in summary.channels.items():
            chk.add_channel(channel, summary.schemas.get(channel.schema_id))
        try:
            decoded = 0
            for schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=False):
                chk.on_message(schema, channel, message, msg)
                decoded += 1
        except Exception as e:
            fail_exit(f"reading/decoding messages failed after {decoded} messages: {describe(e)}")

    try:
        linear, chunks, data_end = linear_pass(path)
    except Exception as e:
        fail_exit(f"linear CRC-validated read of {path} failed: {describe(e)}")
    if data_end is None:
        chk.fail("linear read found no DataEnd record")
    if chunks != len(summary.chunk_indexes):
        chk.fail(f"{chunks} chunks in the data section but {len(summary.chunk_indexes)} in the summary's chunk index")

    # Cross-check message counts: summary statistics, linear pass and decoded.
    linear_total = sum(linear.values())
    if stats is not None:
        if stats.message_count != decoded:
            chk.fail(f"summary statistics say {stats.message_count} messages but {decoded} were decoded")
        for cid, n in stats.channel_message_counts.items():
            if chk.counts[cid] != n:
                topic = chk.channels.get(cid, (f"channel {cid}",))[0]
                chk.fail(f"{topic}: summary statistics say {n} messages, decoded {chk.counts[cid]}")
    if linear_total != decoded or any(linear[c] != chk.counts[c] for c in set(linear) | set(chk.counts)):
        chk.fail(f"linear read found {linear_total} messages, indexed read decoded {decoded} "
                 f"(messages outside the chunk index?)")

    data_crc = "data section CRC valid" if data_end is not None and data_end.data_section_crc else "no data section CRC written"
    print(f"decoded: {decoded} messages (protobuf + json); chunk CRCs valid; {data_crc}; "
          f"summary CRC {'valid' if summary_crc else 'not written'}")
    chk.print_channels()
    chk.finish(required)
    return chk


def run_stream(path):
    """Linear read that survives a missing footer; returns the Checker."""
    size = os.path.getsize(path)
    chk = Checker()
    schemas, channels = {}, {}
    decoders = {}
    factories = decoder_factories()
    footer = False
    stopped = None
    header = None
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Header):
                    header = rec
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    chk.add_channel(rec, schemas.get(rec.schema_id))
                elif isinstance(rec, Message):
                    channel = channels.get(rec.channel_id)
                    if channel is None:
                        chk.fail(f"message for unknown channel id {rec.channel_id}", key="stream-chan")
                        continue
                    schema = schemas.get(channel.schema_id)
                    dec = decoders.get(channel.id)
                    if dec is None:
                        for fac in factories:
                            dec = fac.decoder_for(channel.message_encoding, schema)
                            if dec is not None:
                                break
                        if dec is None:
                            chk.fail(f"{channel.topic}: no decoder for message_encoding "
                                     f"{channel.message_encoding!r}", key=f"nodec-{channel.id}")
                            continue
                        decoders[channel.id] = dec
                    try:
                        msg = dec(rec.data)
                    except Exception as e:
                        chk.fail(f"{channel.topic}: message at log_time {rec.log_time} does not decode: "
                                 f"{describe(e)}", key=f"dec-{channel.id}")
                        continue
                    chk.on_message(schema, channel, rec, msg)
                elif isinstance(rec, Footer):
                    footer = True
        except Exception as e:
            stopped = describe(e)
            # A truncated file ends in a record whose length runs past the end of the file (an
            # unfinished chunk has the placeholder length u64::MAX) or that is cut short, so the
            # read stops at the end of the file. Anything else (a CRC mismatch, garbage in the
            # middle of the file) is corruption.
            at_eof = f.tell() >= size
            truncated = isinstance(e, RecordLengthLimitExceeded) or (at_eof and not isinstance(e, CRCValidationError))
            if not truncated:
                chk.fail(f"{path}: corrupt data at byte ~{f.tell()} of {size}: {stopped}")
    if header is None:
        fail_exit(f"{path}: no MCAP header could be read ({stopped})")
    total = sum(chk.counts.values())
    print(f"file: {path} ({size} bytes)")
    print(f"header: profile {header.profile!r}, library {header.library!r}")
    if footer:
        print("stream: reached the footer (the file is complete)")
    else:
        print(f"stream: no footer; stopped at: {stopped or 'end of data'}")
    print(f"recovered: {total} messages")
    chk.print_channels()
    if total == 0:
        chk.fail("no messages could be recovered")
    return chk


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", help="MCAP file")
    ap.add_argument("--require-topic", action="append", default=[], metavar="TOPIC",
                    help="topic that must be present with >= 1 message (repeatable)")
    ap.add_argument("--stream", action="store_true",
                    help="linear read of a possibly truncated file (no footer needed); reports messages recovered")
    args = ap.parse_args(argv)

    path = args.file
    if not os.path.exists(path):
        fail_exit(f"file not found: {path}")
    if not os.path.isfile(path):
        fail_exit(f"not a regular file: {path}")
    if os.path.getsize(path) == 0:
        fail_exit(f"file is empty: {path}")
    with open(path, "rb") as f:
        magic = f.read(len(MCAP_MAGIC))
    if magic != MCAP_MAGIC:
        fail_exit(f"not an MCAP file (bad magic {magic!r}): {path}")

    if args.stream:
        chk = run_stream(path)
        chk.finish(args.require_topic)
    else:
        chk = run_indexed(path, args.require_topic)

    if chk.fails:
        for msg in chk.fails:
            print(f"FAIL: {msg}")
        print(f"validate_mcap.py: {chk.fail_total()} failure(s) in {path}")
        return 1
    print(f"validate_mcap.py: OK {path}" + (" (stream)" if args.stream else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
