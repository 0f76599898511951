"""Reads an MCAP file whose writer was killed (no summary, maybe a torn last chunk) with the
independent `mcap` Python package's streaming reader, as far as its records are whole, and
prints as JSON the message count per topic (JSON ones checked to parse), the newest log time, and what stopped the reading.
The logger test compares this with what the Rust reader salvaged.

usage: python3 mcap_salvage.py FILE.mcap
"""
import json
import sys

from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader


def main(path):
    topics = {}
    channels = {}
    newest = 0
    stopped_by = None
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Channel):
                    channels[record.id] = (record.topic, record.message_encoding)
                elif isinstance(record, Message):
                    topic, encoding = channels[record.channel_id]
                    if encoding == "json":
                        json.loads(record.data)  # every salvaged JSON message must be valid
                    topics[topic] = topics.get(topic, 0) + 1
                    newest = max(newest, record.log_time)
        except Exception as e:  # the torn end of the file
            stopped_by = f"{type(e).__name__}: {e}"
    print(json.dumps({"topics": topics, "newest_log_time": newest, "stopped_by": stopped_by}))


if __name__ == "__main__":
    main(sys.argv[1])
