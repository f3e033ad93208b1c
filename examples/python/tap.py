#!/usr/bin/env python3
"""Record an amsim run's telemetry (`amsim/telemetry`) to a CSV, through python/amsim_ipc.py.

    amsim run --domain demo --wait-for-taps 1 -o out  # terminal 1
    python examples/python/tap.py --domain demo rows.csv  # terminal 2

Each telemetry message is one whole row of the run's CSV; the tap writes them with amsim's
number format, so with `--wait-for-taps 1` in lockstep its file equals amsim's CSV byte for
byte (tests/ipc_open.rs). In realtime a tap that falls behind loses the oldest rows (the loop
never waits for a tap); the tap says how many it missed.

Exit status: 0 when the run ended and every row from 0 on was seen, 2 when rows are missing,
1 on a protocol error.
"""

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import amsim_ipc as a  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--domain", help="the run's --domain NAME")
    g.add_argument("--domain-file", help="the run's OUT/domain.json")
    ap.add_argument("--timeout", type=float, default=30.0, help="how long to wait for the run, s")
    ap.add_argument("csv", help="the CSV to write")
    args = ap.parse_args()

    s = a.Session(domain=args.domain, domain_file=args.domain_file, timeout=args.timeout,
                  name="py-tap")
    samples = s.info["samples"]
    sub = s.telemetry()
    s.control()
    seen, expected, missing = 0, 0, 0
    stopping_since = None
    with open(args.csv, "w", encoding="utf-8", newline="\n") as f:
        f.write(a.csv_header() + "\n")
        while expected < samples:
            msg = a.take(sub, a.TelemetryMsg)
            if msg is None:
                if s.control().phase == a.PHASE_STOPPING:
                    # Every row the plant published is in our buffer by now; drain, then end.
                    stopping_since = stopping_since or time.monotonic()
                    if time.monotonic() - stopping_since > 0.2:
                        break
                time.sleep(0.0005)
                continue
            a.check_layout(msg, "the telemetry row")
            if msg.k < expected:
                continue  # history already seen
            missing += msg.k - expected
            expected = msg.k + 1
            seen += 1
            f.write(a.csv_line(msg.row) + "\n")
    print(f"tap: {seen} rows of {samples} written to {args.csv}, {missing} missed", file=sys.stderr)
    return 0 if missing == 0 and seen > 0 else 2


if __name__ == "__main__":
    try:
        sys.exit(main())
    except a.ProtocolError as e:
        print(f"error: tap: {e}", file=sys.stderr)
        sys.exit(1)
