"""Reads an MCAP file with the independent `mcap` Python package and prints, as JSON, the
message count, schema encoding and message encoding of every topic, and the metadata names.
The pipeline test compares this with what the Rust reader saw.

usage: python3 mcap_counts.py FILE.mcap
"""
import json
import sys

from mcap.reader import make_reader


def main(path):
    topics = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            t = topics.setdefault(
                channel.topic,
                {
                    "count": 0,
                    "schema_encoding": schema.encoding if schema else None,
                    "message_encoding": channel.message_encoding,
                },
            )
            if channel.message_encoding == "json":
                json.loads(message.data)  # every JSON message must be valid JSON
            t["count"] += 1
        metadata = [m.name for m in reader.iter_metadata()]
    print(json.dumps({"topics": topics, "metadata": metadata}))


if __name__ == "__main__":
    main(sys.argv[1])
