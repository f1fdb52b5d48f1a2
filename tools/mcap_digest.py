#!/usr/bin/env python3
"""Digest of an MCAP file's messages, independent of its chunking.

Usage: python3 tools/mcap_digest.py FILE.mcap [OTHER.mcap]

Prints, per topic, the schema name, the message count and a SHA-256 over the messages in
log-time order (log time, publish time and the payload; a JSON payload is decoded and
re-encoded with sorted keys, so key order does not count). With two files it compares them
and exits 1 when any topic differs. A refactoring keeps these digests; chunk boundaries,
which follow wall-clock time, do not enter them.
"""
import hashlib
import json
import sys

from mcap.reader import make_reader


def digest(path):
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            entry = topics.setdefault(
                channel.topic,
                {"schema": schema.name if schema else "", "count": 0, "hash": hashlib.sha256()},
            )
            if schema is not None:
                entry.setdefault("schema_hash", hashlib.sha256(schema.data).hexdigest()[:16])
            data = message.data
            if channel.message_encoding == "json":
                data = json.dumps(json.loads(data), sort_keys=True).encode()
            h = entry["hash"]
            h.update(message.log_time.to_bytes(8, "little"))
            h.update(message.publish_time.to_bytes(8, "little"))
            h.update(len(data).to_bytes(8, "little"))
            h.update(data)
            entry["count"] += 1
    return {
        t: (e["schema"], e.get("schema_hash", ""), e["count"], e["hash"].hexdigest()[:16])
        for t, e in sorted(topics.items())
    }


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    a = digest(sys.argv[1])
    for topic, (schema, sh, count, h) in a.items():
        print(f"{topic:40} {schema:28} {sh} {count:7} {h}")
    if len(sys.argv) == 2:
        return 0
    b = digest(sys.argv[2])
    differ = sorted(t for t in set(a) | set(b) if a.get(t) != b.get(t))
    for t in differ:
        print(f"DIFFERS {t}: {a.get(t)} vs {b.get(t)}")
    total = sum(v[2] for v in a.values())
    print("same messages" if not differ else f"{len(differ)} topic(s) differ", f"({total} messages)")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
