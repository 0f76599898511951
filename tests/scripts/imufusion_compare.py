#!/usr/bin/env python3
"""imufusion's AHRS (x-io Fusion, from PyPI) over an x-io sensor CSV, with its default settings.

    imufusion_compare.py SENSOR_CSV OUTPUT_CSV

Writes `t_s,roll_deg,pitch_deg,yaw_deg` per input row: imufusion's default convention (NWU
earth frame, z up), Euler angles of its quaternion. Each row's sample period is the
difference of its time and the previous row's (the nominal 1 / sample_rate for the first).
"""

import csv
import sys

import imufusion
import numpy as np


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    source, target = sys.argv[1], sys.argv[2]
    data = np.genfromtxt(source, delimiter=",", skip_header=1)
    if data.ndim != 2 or data.shape[1] != 10:
        print(f"{source}: expected 10 columns of x-io sensor data", file=sys.stderr)
        return 1
    ahrs = imufusion.Ahrs()
    previous = None
    with open(target, "w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(["t_s", "roll_deg", "pitch_deg", "yaw_deg"])
        for row in data:
            t = float(row[0])
            if previous is not None and t > previous:
                ahrs.set_sample_period(t - previous)
            previous = t
            ahrs.update(row[1:4], row[4:7], row[7:10])
            roll, pitch, yaw = imufusion.quaternion_to_euler(ahrs.get_quaternion())
            writer.writerow([f"{t:.9f}", f"{roll:.6f}", f"{pitch:.6f}", f"{yaw:.6f}"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
