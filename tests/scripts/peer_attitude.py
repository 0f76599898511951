#!/usr/bin/env python3
"""Roll and pitch of the peer AHRS filters over an x-io sensor CSV, each with its default settings.

    peer_attitude.py SENSOR_CSV OUTPUT_CSV

* imufusion: x-io's Fusion AHRS (PyPI `imufusion`), gyro, accelerometer and magnetometer, the
  sample period of each row the difference of its time and the previous row's;
* madgwick: Madgwick's filter of the PyPI `ahrs` package, gyro and accelerometer (its IMU
  form: roll and pitch need no magnetometer, and its MARG form assumes a NED frame while x-io's
  is z-up), at the file's mean sample rate.

Writes `t_s,imufusion_roll_deg,imufusion_pitch_deg,madgwick_roll_deg,madgwick_pitch_deg` per
input row: Z-Y-X Euler angles of each filter's quaternion.
"""

import csv
import math
import sys

import imufusion
import numpy as np
from ahrs.filters import Madgwick


def roll_pitch(q):
    """Z-Y-X roll and pitch (degrees) of a (w, x, y, z) quaternion."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return math.degrees(roll), math.degrees(pitch)


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    source, target = sys.argv[1], sys.argv[2]
    data = np.genfromtxt(source, delimiter=",", skip_header=1)
    if data.ndim != 2 or data.shape[1] != 10 or len(data) < 2:
        print(f"{source}: expected rows of 10 columns of x-io sensor data", file=sys.stderr)
        return 1
    t = data[:, 0]
    gyro_deg, accel_g, mag = data[:, 1:4], data[:, 4:7], data[:, 7:10]

    fusion = imufusion.Ahrs()
    fused = []
    previous = None
    for i in range(len(data)):
        if previous is not None and t[i] > previous:
            fusion.set_sample_period(t[i] - previous)
        previous = t[i]
        fusion.update(gyro_deg[i], accel_g[i], mag[i])
        fused.append(roll_pitch(fusion.get_quaternion()))

    rate_hz = (len(t) - 1) / (t[-1] - t[0])
    madgwick = Madgwick(gyr=np.radians(gyro_deg), acc=accel_g * 9.80665, frequency=rate_hz)
    mad = [roll_pitch(q) for q in madgwick.Q]

    with open(target, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(
            ["t_s", "imufusion_roll_deg", "imufusion_pitch_deg", "madgwick_roll_deg", "madgwick_pitch_deg"]
        )
        for i in range(len(data)):
            writer.writerow([f"{t[i]:.9f}"] + [f"{v:.6f}" for v in (*fused[i], *mad[i])])
    return 0


if __name__ == "__main__":
    sys.exit(main())
