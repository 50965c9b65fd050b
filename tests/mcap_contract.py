#!/usr/bin/env python3
"""Checks an fprog trace against the Trace (MCAP) contract of LANGUAGE.md
using only the official `mcap` and `mcap-ros2-support` Python packages (the
stock decoder of the `cdr` message encoding with `ros2msg` schemas) and the
standard library.

Usage: python3 tests/mcap_contract.py FILE.mcap
Exits 0 when the file conforms, 1 with a message naming what does not.
"""

import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

MODES = {"position", "velocity", "force", "impedance", "distance"}
CONTRACT = {
    "/fprog/axes": {
        "t": "number",
        "mode": ("string", 6),
        "f_des": ("number", 6),
        "f_act": ("number", 6),
        "p_pln": ("number", 6),
        "p_cor": ("number", 6),
        "p_des": ("number", 6),
        "p_act": ("number", 6),
    },
    "/fprog/joints": {"t": "number", "q_des": ("number", 6), "q_act": ("number", 6)},
    "/fprog/wrench": {"t": "number", "force": ("number", 3), "torque": ("number", 3)},
    "/fprog/events": {"t": "number", "line": "integer", "text": "string"},
}
# The ros2msg type each contract field must be declared with.
ROS2_TYPES = {"number": "float64", "integer": "uint32", "string": "string"}
METADATA = {
    "fprog.program": {"path", "source"},
    "fprog.parameters": set(),
    "fprog.run": {"seed", "fprog_version"},
    "fprog.final": {"outcome"},
}


class ContractError(Exception):
    pass


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def check_value(topic, index, field, kind, value):
    where = f"{topic} message #{index} field {field!r}"
    if isinstance(kind, tuple):
        item, length = kind
        if not isinstance(value, (list, tuple)) or len(value) != length:
            raise ContractError(f"{where}: expected an array of {length}, got {value!r}")
        for v in value:
            check_value(topic, index, field + "[]", item, v)
        return
    if kind == "number" and not is_number(value):
        raise ContractError(f"{where}: expected a finite number, got {value!r}")
    if kind == "integer" and (not isinstance(value, int) or isinstance(value, bool)):
        raise ContractError(f"{where}: expected an integer, got {value!r}")
    if kind == "string" and not isinstance(value, str):
        raise ContractError(f"{where}: expected a string, got {value!r}")


def declared_fields(msgdef):
    """Field name -> type of a ros2msg definition (comments dropped)."""
    fields = {}
    for line in msgdef.splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) >= 2:
            fields[words[1]] = words[0]
    return fields


def check(path):
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            raise ContractError("the file has no summary section (not finished)")
        topics = {c.topic: c for c in summary.channels.values()}
        for topic, fields in CONTRACT.items():
            channel = topics.get(topic)
            if channel is None:
                raise ContractError(f"channel {topic} is missing (has: {sorted(topics)})")
            if channel.message_encoding != "cdr":
                raise ContractError(f"{topic}: message encoding {channel.message_encoding!r}, not 'cdr'")
            schema = summary.schemas.get(channel.schema_id)
            if schema is None or schema.encoding != "ros2msg":
                raise ContractError(f"{topic}: schema encoding is not 'ros2msg'")
            declared = declared_fields(schema.data.decode())
            for field, kind in fields.items():
                item, length = kind if isinstance(kind, tuple) else (kind, None)
                expected = ROS2_TYPES[item] + (f"[{length}]" if length else "")
                if declared.get(field) != expected:
                    raise ContractError(
                        f"{topic}: schema declares {field!r} as {declared.get(field)!r}, expected {expected!r}"
                    )
        counts = {topic: 0 for topic in CONTRACT}
        last_t = {topic: -math.inf for topic in CONTRACT}
        for _schema, channel, _message, data in reader.iter_decoded_messages(topics=list(CONTRACT)):
            topic = channel.topic
            index = counts[topic]
            counts[topic] += 1
            fields = CONTRACT[topic]
            present = set(data.__slots__)
            if present != set(fields):
                raise ContractError(f"{topic} message #{index}: fields {sorted(present)}, expected {sorted(fields)}")
            for field, kind in fields.items():
                check_value(topic, index, field, kind, getattr(data, field))
            if topic == "/fprog/axes" and not set(data.mode) <= MODES:
                raise ContractError(f"{topic} message #{index}: unknown mode in {data.mode}")
            if data.t < last_t[topic]:
                raise ContractError(f"{topic} message #{index}: t goes back ({data.t} < {last_t[topic]})")
            last_t[topic] = data.t
        if counts["/fprog/axes"] == 0:
            raise ContractError("/fprog/axes has no message")
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        for name, keys in METADATA.items():
            if name not in metadata:
                raise ContractError(f"metadata record {name} is missing (has: {sorted(metadata)})")
            lacking = keys - set(metadata[name])
            if lacking:
                raise ContractError(f"metadata record {name} lacks {sorted(lacking)}")
    return counts


def main():
    if len(sys.argv) != 2:
        print("usage: mcap_contract.py FILE.mcap", file=sys.stderr)
        return 2
    try:
        counts = check(sys.argv[1])
    except ContractError as error:
        print(f"{sys.argv[1]}: violates the fprog trace contract: {error}", file=sys.stderr)
        return 1
    except Exception as error:  # a reader error: not even a readable MCAP
        print(f"{sys.argv[1]}: cannot be read as MCAP: {type(error).__name__}: {error}", file=sys.stderr)
        return 1
    listing = ", ".join(f"{topic} {n}" for topic, n in counts.items())
    print(f"{sys.argv[1]}: conforms ({listing})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
