"""An independent Zenoh client (the eclipse-zenoh package) for the bridge tests.

    zenoh_client.py listen ENDPOINT KEY SECONDS
        subscribes to KEY through a session connected to ENDPOINT for SECONDS and prints one
        JSON object: per key, the count, the encodings seen, and for JSON payloads the header
        sequence numbers' first, last and gaps.
    zenoh_client.py garbage ENDPOINT PREFIX
        puts what a bridge must refuse on PREFIX's keys (bad bytes, wrong encodings, another
        layout, another type, a key of no imported channel), then one valid JSON fused state,
        and prints the JSON list of what it sent.
"""

import json
import sys
import time

import zenoh


def session(endpoint):
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def listen(endpoint, key, seconds):
    seen = {}

    def on_sample(sample):
        k = str(sample.key_expr)
        entry = seen.setdefault(k, {"count": 0, "encodings": [], "seqs": []})
        entry["count"] += 1
        encoding = str(sample.encoding)
        if encoding not in entry["encodings"]:
            entry["encodings"].append(encoding)
        if encoding.startswith("application/json"):
            entry["seqs"].append(json.loads(sample.payload.to_bytes())["header"]["seq"])

    s = session(endpoint)
    sub = s.declare_subscriber(key, on_sample)
    time.sleep(seconds)
    sub.undeclare()
    s.close()
    out = {}
    for k, e in seen.items():
        seqs = e.pop("seqs")
        if seqs:
            e["first_seq"] = seqs[0]
            e["last_seq"] = seqs[-1]
            e["gaps"] = sum(max(0, b - a - 1) for a, b in zip(seqs, seqs[1:]))
        out[k] = e
    print(json.dumps(out))


def garbage(endpoint, prefix):
    s = session(endpoint)
    # Let the session reach the bridge and learn its subscriptions before putting.
    time.sleep(1.5)
    fused = "application/octet-stream;shmfusion/v3/FusedState"
    key = f"shmfusion/{prefix}/fused/complementary"
    state = {
        "header": {"seq": 7, "sample_ns": 1000, "publish_ns": 2000, "source_id": 99, "reserved": 0},
        "estimator": "complementary",
        "tick": 7,
        "status": 0,
        "reserved": 0,
        "imu_sample_ns": 900,
        "attitude_wxyz": [1.0, 0.0, 0.0, 0.0],
        "roll_rad": 0.0,
        "pitch_rad": 0.0,
        "yaw_rad": 0.0,
        "angular_rate_rad_s": [0.0, 0.0, 0.0],
        "acceleration_m_s2": [0.0, 0.0, 0.0],
        "velocity_m_s": [0.0, 0.0, 0.0],
        "position_m": [0.0, 0.0, 0.0],
        "covariance_diagonal": [-1.0] * 15,
    }
    sent = [
        ("decode", key, b"\x01\x02garbage", fused),
        ("decode", key, b"", fused),
        ("decode", key, b'{"header": 1}', "application/json;shmfusion/v3/FusedState"),
        ("encoding", key, json.dumps(state).encode(), "text/plain"),
        ("encoding", key, b"\x00" * 64, "application/octet-stream"),
        ("layout", key, b"\x00" * 64, "application/octet-stream;shmfusion/v999/FusedState"),
        ("type", key, b"\x00" * 64, "application/octet-stream;shmfusion/v3/ImuSample"),
        ("key", f"shmfusion/{prefix}/fused/nosuch", json.dumps(state).encode(),
         "application/json;shmfusion/v3/FusedState"),
        ("valid", key, json.dumps(state).encode(), "application/json;shmfusion/v3/FusedState"),
    ]
    for _, k, payload, encoding in sent:
        s.put(k, payload, encoding=zenoh.Encoding(encoding))
        time.sleep(0.05)
    time.sleep(0.5)
    s.close()
    print(json.dumps([why for why, *_ in sent]))


if __name__ == "__main__":
    if sys.argv[1] == "listen":
        listen(sys.argv[2], sys.argv[3], float(sys.argv[4]))
    elif sys.argv[1] == "garbage":
        garbage(sys.argv[2], sys.argv[3])
    else:
        sys.exit(f"unknown command {sys.argv[1]}")
