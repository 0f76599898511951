"""A Foxglove WebSocket client that knows nothing of shmfusion: connects to a live view, reads
the advertised channels, subscribes to TOPICS, and for up to SECONDS collects the messages that
arrive, validating each against its advertised schema (`jsonschema` for JSON channels, Google's
protobuf runtime for protobuf ones). Prints, as JSON: the advertised topics with their schema
names and encodings, per subscribed topic the count received, the invalid count and the first
message decoded, and the errors.

usage: python3 foxglove_client.py PORT SECONDS TOPIC...
"""
import asyncio
import base64
import json
import struct
import sys
import time

import jsonschema
import websockets
from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory

SUBPROTOCOL = "foxglove.sdk.v1"


def protobuf_class(pool, channel):
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    for f in files.file:
        try:
            pool.Add(f)
        except TypeError:
            pass  # a file another schema brought already
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


def decoder(pool, channel):
    """A function that decodes and validates one message of `channel`, or raises."""
    if channel["encoding"] == "json":
        document = json.loads(channel["schema"])
        validator = jsonschema.validators.validator_for(document)(document)

        def decode(payload):
            value = json.loads(payload)
            validator.validate(value)
            return value

        return decode
    if channel["encoding"] == "protobuf":
        cls = protobuf_class(pool, channel)
        return lambda payload: json_format.MessageToDict(cls.FromString(payload))
    raise ValueError(f"unknown encoding {channel['encoding']}")


async def main(port, seconds, topics):
    result = {"server": None, "advertised": {}, "received": {}, "errors": []}
    pool = descriptor_pool.DescriptorPool()
    async with websockets.connect(
        f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None
    ) as ws:
        result["subprotocol"] = ws.subprotocol
        channels = {}
        deadline = time.monotonic() + seconds
        # The server says who it is, then advertises its channels.
        while time.monotonic() < deadline and not all(t in channels for t in topics):
            message = json.loads(await asyncio.wait_for(ws.recv(), deadline - time.monotonic()))
            if message["op"] == "serverInfo":
                result["server"] = message.get("name")
            elif message["op"] == "advertise":
                for channel in message["channels"]:
                    channels[channel["topic"]] = channel
                    result["advertised"][channel["topic"]] = {
                        "schema": channel.get("schemaName"),
                        "encoding": channel["encoding"],
                    }
        subscriptions = {}
        for n, topic in enumerate(t for t in topics if t in channels):
            channel = channels[topic]
            subscriptions[n + 1] = (topic, decoder(pool, channel))
            result["received"][topic] = {"count": 0, "invalid": 0, "first": None}
        await ws.send(
            json.dumps(
                {
                    "op": "subscribe",
                    "subscriptions": [
                        {"id": n, "channelId": channels[t]["id"]} for n, (t, _) in subscriptions.items()
                    ],
                }
            )
        )
        while time.monotonic() < deadline:
            if all(r["count"] >= 3 for r in result["received"].values()):
                break
            try:
                frame = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
            except asyncio.TimeoutError:
                break
            if isinstance(frame, str):
                continue  # status, further advertisements
            if frame[0] != 1:
                continue  # not message data
            subscription, log_time = struct.unpack_from("<IQ", frame, 1)
            topic, decode = subscriptions[subscription]
            r = result["received"][topic]
            r["count"] += 1
            try:
                value = decode(frame[13:])
                if r["first"] is None:
                    r["first"] = value
                    r["log_time"] = log_time
            except Exception as e:
                r["invalid"] += 1
                if len(result["errors"]) < 10:
                    result["errors"].append(f"{topic}: {type(e).__name__}: {e}")
    print(json.dumps(result))


if __name__ == "__main__":
    asyncio.run(main(int(sys.argv[1]), float(sys.argv[2]), sys.argv[3:]))
