#!/usr/bin/env python3
"""A controller of amsim's IPC plant written in Python against python/amsim_ipc.py only.

    amsim run --external controller --domain demo      # terminal 1
    python examples/python/controller.py --domain demo # terminal 2

It takes amsim's `controller` role: for every sample k it pairs the observer's estimate with
the plant's measurement of the same k and answers with the command of sample k — a PD law on
position and attitude that cancels the observer's disturbance estimates (D̂/m, L̂) and inverts
the thrust vector for the desired angles. Plant parameters and the set-point come from the
run's scenario (domain.json). On the paper scenario it holds the set-point (0, 1, 1) within
5 cm from t = 3 s on (measured: 2.4 cm), except in the 1.5 s after the wind's jump at
t = 20 s (eq. 29: D/m steps by ≈ −14.7 m/s² on every axis; the observer needs ≈ 0.1 s to follow),
where it stays within 35 cm (measured: 29 cm; CNGFTSM: 3.8 cm), and within 5 cm again after
(measured: 0.7 cm). tests/ipc_open.rs checks these bounds. It ignores the paper's force
stage: x is held at x_d.

Exit status: 0 when the run ends (the orchestrator says stop), 1 on a protocol error, 4 when
nothing arrives for the run's watchdog time.
"""

import argparse
import math
import os
import sys
import time
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
import amsim_ipc as a  # noqa: E402
import iceoryx2 as iox2  # noqa: E402

RING = 64


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--domain", help="the run's --domain NAME")
    g.add_argument("--domain-file", help="the run's OUT/domain.json")
    ap.add_argument("--timeout", type=float, default=30.0, help="how long to wait for the run, s")
    ap.add_argument("--wn", type=float, default=5.0, help="position loop natural frequency, rad/s")
    ap.add_argument("--wn-att", type=float, default=25.0, help="attitude loop natural frequency")
    ap.add_argument(
        "--stale-index",
        type=int,
        default=None,
        metavar="K",
        help="(testing the plant's check) from sample K on, send the previous sample's index",
    )
    args = ap.parse_args()

    s = a.Session(domain=args.domain, domain_file=args.domain_file, timeout=args.timeout,
                  name="py-controller")
    sc = tomllib.loads(s.info["scenario_toml"])
    plant, ref = sc["plant"], sc["reference"]
    m, grav, ix, iy, iz, arm = (plant[k] for k in ("m", "g", "ix", "iy", "iz", "l"))
    xd, yd, zd, psid = ref["x_d"], ref["y_d"], ref["z_d"], ref["psi_d"]
    kp, kd = args.wn**2, 2.0 * args.wn
    kpa, kda = args.wn_att**2, 2.0 * args.wn_att
    watchdog = max(s.info["watchdog_ms"] / 1000.0, 1.0)
    lockstep = s.info["mode"] == "lockstep"

    s.join("controller")
    meas_in = s.subscriber(a.MEASUREMENT, a.MeasurementMsg)
    est_in = s.subscriber(a.ESTIMATE, a.EstimateMsg)
    out = s.publisher(a.COMMAND, a.CommandMsg)
    bell = s.notifier(a.COMMAND)
    inbox = s.listener(a.ESTIMATE)
    s.ready()
    if not s.wait_for_go():
        s.finish(True)
        return 0

    ring = [None] * RING
    last = time.monotonic()
    wait = iox2.Duration.from_millis(20)
    while True:
        inbox.timed_wait(wait)
        if s.should_stop():
            break
        while (mm := a.take(meas_in, a.MeasurementMsg)) is not None:
            a.check_layout(mm, "the measurement")
            ring[mm.k % RING] = mm
        pending = []
        while (e := a.take(est_in, a.EstimateMsg)) is not None:
            a.check_layout(e, "the estimate")
            pending.append(e)
        if not lockstep:
            pending = pending[-1:]  # realtime: only the newest estimate matters
        for e in pending:
            recv = a.now_ns()
            meas = ring[e.k % RING]
            t_wait = time.monotonic()
            # The plant delivers the measurement to its subscribers one after the other: the
            # observer's estimate may overtake our copy. Lockstep: wait for it (bounded);
            # realtime: skip the estimate if its measurement is not there.
            while meas is None or meas.k != e.k:
                while (mm := a.take(meas_in, a.MeasurementMsg)) is not None:
                    ring[mm.k % RING] = mm
                meas = ring[e.k % RING]
                if meas is not None and meas.k == e.k:
                    break
                if not lockstep:
                    break
                if time.monotonic() - t_wait > watchdog:
                    print(f"error: controller: no measurement for sample {e.k}", file=sys.stderr)
                    s.finish(False)
                    return 4
            if meas is None or meas.k != e.k:
                continue
            cmd = law(meas, e, m, grav, ix, iy, iz, arm, (xd, yd, zd, psid), kp, kd, kpa, kda)
            k = e.k
            if args.stale_index is not None and k >= args.stale_index:
                k = max(k - 1, 0)
            cmd.k, cmd.t = k, e.t
            cmd.chain_ns[0], cmd.chain_ns[1], cmd.chain_ns[2] = e.meas_sent_ns, e.obs_recv_ns, e.sent_ns
            cmd.ctl_recv_ns = recv
            cmd.sent_ns = a.now_ns()
            a.send(out, bell, cmd)
            s.set_done(e.k + 1)
            last = time.monotonic()
        if time.monotonic() - last > max(watchdog, 10.0):
            print("error: controller: watchdog: no estimate from the observer", file=sys.stderr)
            s.finish(False)
            return 4
    s.finish(True)
    return 0


def law(meas, est, m, grav, ix, iy, iz, arm, ref, kp, kd, kpa, kda):
    """The PD law: the CommandMsg of one sample (k, t and timestamps filled by the caller)."""
    x, y, z, phi, theta, psi, vx, vy, vz, p, q, r = meas.state
    xd, yd, zd, psid = ref
    ux = kp * (xd - x) - kd * vx - est.d_m[0]
    uy = kp * (yd - y) - kd * vy - est.d_m[1]
    uz = kp * (zd - z) - kd * vz - est.d_m[2]
    u1 = m * math.sqrt(ux * ux + uy * uy + (uz + grav) ** 2)
    sp, cp = math.sin(psi), math.cos(psi)
    phid = math.asin(max(-1.0, min(1.0, m * (ux * sp - uy * cp) / u1)))
    thetad = math.atan2(ux * cp + uy * sp, uz + grav)
    u2 = ix / arm * (kpa * (phid - phi) - kda * p - est.l[0])
    u3 = iy / arm * (kpa * (thetad - theta) - kda * q - est.l[1])
    u4 = iz / arm * (kpa * (psid - psi) - kda * r - est.l[2])
    c = a.CommandMsg()
    c.layout = a.LAYOUT_VERSION
    c.command.u[:] = [u1, u2, u3, u4]
    c.command.virt[:] = [ux, uy, uz]
    c.d_m[:] = list(est.d_m)
    c.l[:] = list(est.l)
    c.ref_pos[:] = [xd, yd, zd]
    c.ref_psi_force_rate[:] = [psid, 0.0, 0.0]
    c.desired_angles[:] = [phid, thetad]
    return c


if __name__ == "__main__":
    try:
        sys.exit(main())
    except a.ProtocolError as e:
        print(f"error: controller: {e}", file=sys.stderr)
        sys.exit(1)
