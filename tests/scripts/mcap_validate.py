"""Validates every message of an MCAP log against its own schema, with validators that know
nothing of shmfusion: `jsonschema` for the JSON channels (and no NaN or infinity literals, which
JSON has not), and Google's `protobuf` runtime for the well-known Foxglove channels (each message
must parse with the schema's file descriptors and carry no unknown field). Prints, as JSON, per
topic: count, schema name, encodings, invalid count; the first errors; the range of log times;
and a few decoded values the Rust test checks (frames, latitudes, log names).

usage: python3 mcap_validate.py FILE.mcap
"""
import json
import sys

import jsonschema
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.unknown_fields import UnknownFieldSet
from mcap.reader import make_reader


def no_constants(name):
    raise ValueError(f"{name} is not JSON")


class Protobuf:
    """Message classes built from the schemas' FileDescriptorSets."""

    def __init__(self):
        self.pool = descriptor_pool.DescriptorPool()
        self.classes = {}

    def message_class(self, schema):
        if schema.name not in self.classes:
            files = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
            for f in files.file:
                try:
                    self.pool.Add(f)
                except TypeError:
                    pass  # already added by an earlier schema
            descriptor = self.pool.FindMessageTypeByName(schema.name)
            self.classes[schema.name] = message_factory.GetMessageClass(descriptor)
        return self.classes[schema.name]


def unknown_fields(message):
    """Whether a parsed message (or one nested in it) has fields its schema does not know."""
    if len(UnknownFieldSet(message)) > 0:
        return True
    for field, value in message.ListFields():
        if field.message_type is None:
            continue
        repeated = getattr(field, "is_repeated", None)
        if repeated is None:
            repeated = field.label == field.LABEL_REPEATED
        values = value if repeated else [value]
        if any(unknown_fields(v) for v in values):
            return True
    return False


def main(path):
    topics = {}
    errors = []
    validators = {}
    protobuf = Protobuf()
    decoded = {"frames": [], "latitudes": [], "log_names": [], "log_levels": []}
    times = []
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            t = topics.setdefault(
                channel.topic,
                {
                    "count": 0,
                    "invalid": 0,
                    "schema": schema.name if schema else None,
                    "schema_encoding": schema.encoding if schema else None,
                    "message_encoding": channel.message_encoding,
                },
            )
            t["count"] += 1
            times.append(message.log_time)
            try:
                if channel.message_encoding == "json":
                    if schema.id not in validators:
                        document = json.loads(schema.data)
                        cls = jsonschema.validators.validator_for(document)
                        cls.check_schema(document)
                        validators[schema.id] = cls(document)
                    value = json.loads(message.data, parse_constant=no_constants)
                    validators[schema.id].validate(value)
                elif channel.message_encoding == "protobuf":
                    m = protobuf.message_class(schema).FromString(message.data)
                    if unknown_fields(m):
                        raise ValueError("fields the schema does not know")
                    if schema.name == "foxglove.FrameTransform":
                        pair = [m.parent_frame_id, m.child_frame_id]
                        if pair not in decoded["frames"]:
                            decoded["frames"].append(pair)
                    elif schema.name == "foxglove.LocationFix" and len(decoded["latitudes"]) < 5:
                        decoded["latitudes"].append(m.latitude)
                    elif schema.name == "foxglove.Log":
                        if m.name not in decoded["log_names"]:
                            decoded["log_names"].append(m.name)
                        if m.level not in decoded["log_levels"]:
                            decoded["log_levels"].append(m.level)
                else:
                    raise ValueError(f"unknown message encoding {channel.message_encoding}")
            except Exception as e:  # every kind of failure counts, with its reason
                t["invalid"] += 1
                if len(errors) < 10:
                    errors.append(f"{channel.topic} #{message.sequence}: {type(e).__name__}: {e}")
    print(
        json.dumps(
            {
                "topics": topics,
                "errors": errors,
                "first_log_time": min(times) if times else None,
                "last_log_time": max(times) if times else None,
                "decoded": decoded,
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1])
