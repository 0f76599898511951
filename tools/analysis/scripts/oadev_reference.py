#!/usr/bin/env python3
"""Reference overlapping Allan deviation with allantools, for the cross-check test.

Usage: oadev_reference.py CSV COLUMN RATE_HZ TAUS_JSON
Reads COLUMN of CSV (header row, '#' comments), computes allantools.oadev(data_type="freq")
at the given taus and prints {"tau_s": [...], "adev": [...], "n": [...]} as JSON on stdout.
"""
import csv
import json
import sys

import allantools
import numpy as np


def main() -> int:
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    path, column, rate, taus = sys.argv[1], sys.argv[2], float(sys.argv[3]), json.loads(sys.argv[4])
    with open(path, newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        data = np.array([float(row[column]) for row in rows])
    tau_s, adev, _, n = allantools.oadev(data, rate=rate, data_type="freq", taus=np.array(taus))
    json.dump({"tau_s": tau_s.tolist(), "adev": adev.tolist(), "n": n.tolist()}, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
