#!/usr/bin/env python3
"""The navigation figures of README.md ("Evaluation: `shmfusion eval`"), measured afresh.

Runs `shmfusion sim` and `shmfusion eval --json` over several seeds for every rig and scenario
the issue-12 acceptance criteria name and prints a Markdown table of the median and the worst
seed of each figure, beside its target.

    cargo build --release -p shmfusion
    python3 tools/shmfusion/scripts/nav_table.py [--bin target/release/shmfusion] \
        [--seeds 1-5] [--duration 300] [--work DIR]

The simulator files are written to --work (a temporary directory unless given) and reused when
they already exist there, so a second run with the same --work only re-evaluates.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def example(name):
    return os.path.join(ROOT, "config", "examples", name)


def seeds_of(text):
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


class Fit:
    """A rig evaluated with `--fit-window SECONDS` instead of eval's default (60 s)."""

    def __init__(self, config, seconds):
        self.config, self.seconds = config, seconds


class Runner:
    def __init__(self, binary, work, duration):
        self.binary, self.work, self.duration = binary, work, duration
        self.reports = {}

    def report(self, config, scenario, seed):
        extra = []
        if isinstance(config, Fit):
            config, extra = config.config, ["--fit-window", f"{config.seconds:g}"]
        key = (config, scenario, seed, tuple(extra))
        if key in self.reports:
            return self.reports[key]
        stem = f"{os.path.splitext(config)[0]}-{scenario}-{seed}-{self.duration:g}"
        csv = os.path.join(self.work, stem + ".csv")
        env = dict(os.environ, RUST_LOG="warn")
        if not os.path.exists(csv):
            subprocess.run(
                [self.binary, "sim", "--config", example(config), "--scenario", scenario,
                 "--duration", str(self.duration), "--seed", str(seed), "--output", csv + ".part"],
                check=True, env=env)
            os.replace(csv + ".part", csv)
        out = subprocess.run(
            [self.binary, "eval", "--config", example(config), "--input", csv, "--json", *extra],
            check=True, env=env, capture_output=True, text=True).stdout
        report = {e["estimator"]: e for e in json.loads(out)["estimators"]}
        self.reports[key] = report
        return report


def checkpoint(e, t_s, field):
    for c in e["checkpoints"]:
        if c["t_s"] == t_s:
            return c[field]
    return None


def tilt(e):
    return max(e["roll_rms_deg"], e["pitch_rms_deg"])


def figures(duration):
    """(label, config, scenario, function of the reports of (this rig, this seed) -> value,
    target text, 'max' if smaller is better and the target an upper bound)."""
    end = 300.0 if duration >= 300 else 60.0
    rows = []
    imu = "nav-imu.toml"
    rows.append(("standing: lns position error at 300 s, m", imu, "static",
                 lambda r: checkpoint(r["lns"], end, "position_m"), "≤ 0.1"))
    rows.append(("standing: lns attitude error (largest angle) at 300 s, °", imu, "static",
                 lambda r: checkpoint(r["lns"], end, "attitude_deg"), "≤ 0.2"))
    rows.append(("standing: lns roll/pitch RMS, °", imu, "static",
                 lambda r: tilt(r["lns"]), "≤ 0.3"))
    rows.append(("standing: lns yaw RMS, °", imu, "static",
                 lambda r: r["lns"]["yaw_rms_deg"], "≤ 2"))
    for scenario, c_target in (("straight", "≤ 0.006"), ("manoeuvre", "≤ 0.011")):
        rows.append((f"{scenario}: lns c over 60 s, m/s²", imu, scenario,
                     lambda r: r["lns"]["growth_c_m_s2"], c_target))
        rows.append((f"{scenario}: lns_dissertation c over 60 s, m/s²", imu, scenario,
                     lambda r: r["lns_dissertation"]["growth_c_m_s2"], "—"))
        rows.append((f"{scenario}: lns roll/pitch RMS, °", imu, scenario,
                     lambda r: tilt(r["lns"]), "≤ 0.3"))
        rows.append((f"{scenario}: lns yaw RMS, °", imu, scenario,
                     lambda r: r["lns"]["yaw_rms_deg"], "≤ 2"))
        rows.append((f"{scenario}: lns position error at {end:g} s, m", imu, scenario,
                     lambda r: checkpoint(r["lns"], end, "position_m"), "—"))
    for scenario in ("straight", "manoeuvre", "static"):
        rows.append((f"{scenario}: error_state yaw RMS / gravity_kf (gyro-only) yaw RMS", imu,
                     scenario,
                     lambda r: r["error_state"]["yaw_rms_deg"] / r["gravity_kf"]["yaw_rms_deg"],
                     "≤ 1.2"))
    for scenario in ("straight", "manoeuvre"):
        rows.append((f"{scenario} with GNSS: error_state pitch RMS / IMU-only pitch RMS",
                     ("nav-gnss.toml", imu), scenario,
                     lambda r, s: r["error_state"]["pitch_rms_deg"]
                     / s["error_state"]["pitch_rms_deg"],
                     "≤ 1.5"))
        rows.append((f"{scenario} with GNSS: error_state pitch RMS, °", "nav-gnss.toml", scenario,
                     lambda r: r["error_state"]["pitch_rms_deg"], "—"))
        rows.append((f"{scenario} IMU only: error_state pitch RMS, °", imu, scenario,
                     lambda r: r["error_state"]["pitch_rms_deg"], "—"))
    for scenario in ("straight", "manoeuvre"):
        rows.append((f"{scenario} with magnetometer: complementary yaw RMS, °", "nav-mag.toml",
                     scenario, lambda r: r["complementary"]["yaw_rms_deg"], "≤ 2"))
    for scenario, printed in (("straight", 0.012), ("manoeuvre", 0.022)):
        rows.append((f"mpu6050-seed {scenario}: lns_dissertation c over 60 s, m/s²",
                     "dissertation.toml", scenario,
                     lambda r: r["lns_dissertation"]["growth_c_m_s2"],
                     f"{printed} ± 30 %"))
        # The printed figure is read at 10 s ("1.2 m in 10 s", digest fusion-lns.md §1.5,
        # L6276-6278); the printed model's error grows faster than t², so the 60 s fit is not it.
        rows.append((f"mpu6050-seed {scenario}: lns_dissertation c over the first 10 s, m/s²",
                     Fit("dissertation.toml", 10), scenario,
                     lambda r: r["lns_dissertation"]["growth_c_m_s2"],
                     f"{printed} ± 30 %"))
        rows.append((f"mpu6050-seed {scenario}: lns c / lns_dissertation c",
                     "dissertation.toml", scenario,
                     lambda r: r["lns"]["growth_c_m_s2"] / r["lns_dissertation"]["growth_c_m_s2"],
                     "≤ 0.5"))
    return rows


def fmt(v):
    return "—" if v is None else f"{v:.4g}"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "shmfusion"))
    p.add_argument("--seeds", default="1-5", help="a seed or an inclusive range, e.g. 1-5")
    p.add_argument("--duration", type=float, default=300.0)
    p.add_argument("--work", help="directory for the simulator files (kept)")
    p.add_argument("--json", action="store_true", help="print every seed's value as JSON")
    args = p.parse_args()
    seeds = seeds_of(args.seeds)
    work = args.work or tempfile.mkdtemp(prefix="nav-table-")
    os.makedirs(work, exist_ok=True)
    run = Runner(args.bin, work, args.duration)
    table = []
    for label, config, scenario, value, target in figures(args.duration):
        values = []
        for seed in seeds:
            if isinstance(config, tuple):
                v = value(*(run.report(c, scenario, seed) for c in config))
            else:
                v = value(run.report(config, scenario, seed))
            values.append(v)
        table.append((label, target, values))
        print(f"{label}: {[fmt(v) for v in values]}", file=sys.stderr)
    if args.json:
        print(json.dumps([{"figure": l, "target": t, "seeds": seeds, "values": v}
                          for l, t, v in table], indent=1))
        return
    print(f"Seeds {args.seeds}, {args.duration:g} s each (median and worst over seeds):\n")
    print("| figure | median | worst | target |")
    print("|---|---|---|---|")
    for label, target, values in table:
        known = [v for v in values if v is not None]
        median = statistics.median(known) if known else None
        # Every figure is an error or an error ratio: the worst seed is the largest, except for
        # the reproduction of a printed figure, where it is the farthest from it.
        if "± 30 %" in target and known:
            printed = float(target.split()[0])
            worst = max(known, key=lambda v: abs(v - printed))
        else:
            worst = max(known) if known else None
        print(f"| {label} | {fmt(median)} | {fmt(worst)} | {target} |")


if __name__ == "__main__":
    main()
