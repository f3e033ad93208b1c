#!/usr/bin/env python3
"""The paper scenario's closed loop (CNGFTSM + ESO) as a plain Python + NumPy scalar loop.

A second, independent implementation of docs/MODEL.md (sections 1-5, 7 and 8), written from the
specification rather than translated from the Rust crates. It serves two purposes:

* the *baseline* of issue 12: "the same run in a plain NumPy scalar loop (no files written)",
  which `cargo bench --bench whole_command` runs side by side with `amsim simulate`;
* a *cross-check*: `tests/numpy_baseline.rs` compares its trajectory and metrics with
  `amsim simulate -c cngftsm` (they use different maths libraries, so they agree closely but not
  bit for bit).

What it implements (MODEL.md section in brackets):

* plant [1]: the 12-state rigid body of eqs. (1)-(2), no actuator limits;
* disturbances [2]: the scenario's ``[disturbance]`` terms (``none``, ``constant``, ``paper``,
  ``sinusoid``), evaluated at every Runge-Kutta stage time;
* reference [3]: position set-points, force mode on x from ``force_start`` with
  ``F_d = min(force_rate (t - force_start), force_max)``, ``theta_d = atan(F_d / (m g))``;
* observers [4]: the two linear ESOs, "realized" input, advanced by their exact zero-order-hold
  solution (the matrix exponential of ``[[A h, B h], [0, 0]]``);
* law [5]: CNGFTSM with the saturated switching term and the exact surface derivative, the
  ``asin`` angle inversion, desired-angle rates zero, U4 scaled by 1/l, the tilt guard;
* loop [7]: sample t_k = k h: measure, advance the observer (not at t_0), compute the command,
  integrate with one fixed-step RK4 step per sample (``substeps`` of them) with the command held;
* metrics [8]: the numbers ``amsim simulate`` prints (settle times, rho, force settle, force
  error, Figure 10 indices on y, ESO error and best-fit delay).

Only what the paper scenario uses is implemented: a scenario file that turns on anything else
(another ``[options]`` value, contact, sensor noise, rotors, model mismatch, reference phases) is
refused with a message naming the key, exit status 1.

Usage::

    python python/baseline/paper_loop.py [--scenario FILE] [--set KEY=VALUE ...]
                                         [--dump CSV --dump-every N] [--json] [--quiet]

Nothing is written unless ``--dump`` is given (the trajectory at every N-th sample, for the
test). ``--json`` prints the metrics and the loop's own wall time as one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
PAPER_TOML = REPO / "controller" / "scenarios" / "paper.toml"

#: MODEL.md section 9 columns, in order (the first 43; amsim appends F_meas, F_contact).
COLUMNS = (
    "t,x,y,z,phi,theta,psi,vx,vy,vz,p,q,r,U1,U2,U3,U4,ux_cmd,uy_cmd,uz_cmd,phi_d,theta_d,F,F_d,"
    "Fx_thrust,Dx_m,Dy_m,Dz_m,Dhat_x_m,Dhat_y_m,Dhat_z_m,L_phi,L_theta,L_psi,Lhat_phi,"
    "Lhat_theta,Lhat_psi,s_x,s_y,s_z,s_phi,s_theta,s_psi"
).split(",")
COL = {name: i for i, name in enumerate(COLUMNS)}

#: The [options] this implementation has: MODEL.md's defaults.
DEFAULT_OPTIONS = {
    "switching": "sat",
    "surface_derivative": "exact",
    "angle_inversion": "asin",
    "desired_rate": "zero",
    "u4_scaling": "restored",
    "eso_input": "realized",
    "force_feedback": "estimate",
}


class ScenarioError(Exception):
    """A scenario this baseline cannot run (the message names the key)."""


# ----------------------------------------------------------------------------------------------
# Scenario
# ----------------------------------------------------------------------------------------------


def deep_merge(base: dict, over: dict) -> dict:
    """``base`` with the keys of ``over`` replacing or merging into it (tables recursively)."""
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def parse_set(arg: str) -> tuple[list[str], object]:
    """``a.b.c=VALUE`` into (["a", "b", "c"], value); the value is read as TOML."""
    if "=" not in arg:
        raise ScenarioError(f"--set {arg!r}: expected KEY=VALUE")
    key, raw = arg.split("=", 1)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key.strip().split("."), value


def load_scenario(path: Path | None, sets: list[str]) -> dict:
    """The paper TOML, overlaid by ``path`` (keys it omits keep the paper values) and ``sets``."""
    with open(PAPER_TOML, "rb") as f:
        sc = tomllib.load(f)
    if path is not None:
        try:
            with open(path, "rb") as f:
                sc = deep_merge(sc, tomllib.load(f))
        except OSError as e:
            raise ScenarioError(f"scenario file {path}: {e.strerror}") from e
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"scenario file {path}: {e}") from e
    for s in sets:
        keys, value = parse_set(s)
        node = sc
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ScenarioError(f"--set {s}: {k} is not a table")
        node[keys[-1]] = value
    check_supported(sc)
    return sc


def check_supported(sc: dict) -> None:
    """Refuse what this baseline does not implement, naming the key."""
    for k, v in DEFAULT_OPTIONS.items():
        got = sc.get("options", {}).get(k, v)
        if got != v:
            raise ScenarioError(f"options.{k} = {got!r}: this baseline implements only {v!r}")
    if sc.get("contact", {}).get("enabled", False):
        raise ScenarioError("contact.enabled = true: this baseline has no contact surface")
    if sc.get("actuators", {}).get("enabled", False):
        raise ScenarioError("actuators.enabled = true: this baseline has no rotor model")
    for k in ("mass", "inertia", "disturbance"):
        if sc.get("mismatch", {}).get(k, 1.0) != 1.0:
            raise ScenarioError(f"mismatch.{k} != 1: this baseline has no model mismatch")
    sensors = sc.get("sensors", {})
    if sensors.get("attitude", "none") != "none":
        raise ScenarioError("sensors.attitude: this baseline has no sensor noise")
    for k in ("position_sigma", "velocity_sigma", "rate_sigma"):
        if sensors.get(k, 0.0) != 0.0:
            raise ScenarioError(f"sensors.{k} != 0: this baseline has no sensor noise")
    if "phases" in sc.get("reference", {}):
        raise ScenarioError("reference.phases: this baseline has only the paper's single switch")
    sim = sc["simulation"]
    for k in ("h", "duration"):
        if not (isinstance(sim[k], (int, float)) and math.isfinite(sim[k]) and sim[k] > 0):
            raise ScenarioError(f"simulation.{k} = {sim[k]!r}: must be a positive number")
    if not (isinstance(sim["substeps"], int) and sim["substeps"] >= 1):
        raise ScenarioError(f"simulation.substeps = {sim['substeps']!r}: must be an integer >= 1")


def disturbance(terms: list[dict], where: str):
    """A function of t: the sum of the channel's terms (MODEL.md section 2 / eq. 29)."""
    parts = []
    for i, term in enumerate(terms):
        kind = term.get("kind")
        if kind == "none":
            continue
        if kind == "constant":
            value = float(term["value"])
            parts.append(lambda t, v=value: v)
        elif kind == "paper":
            base, amp, w = float(term["base"]), float(term["amplitude"]), float(term["omega"])
            t1, t2 = float(term.get("t1", 10.0)), float(term.get("t2", 20.0))

            # The boundary instants belong to the earlier branch.
            def paper(t, base=base, amp=amp, w=w, t1=t1, t2=t2):
                if t <= t1:
                    return base
                if t <= t2:
                    return base + amp * math.cos(w * t)
                return -base - amp * math.sin(w * t)

            parts.append(paper)
        elif kind == "sinusoid":
            amp, w = float(term["amplitude"]), float(term["omega"])
            ph, off = float(term.get("phase", 0.0)), float(term.get("offset", 0.0))
            parts.append(lambda t, a=amp, w=w, ph=ph, o=off: o + a * math.sin(w * t + ph))
        else:
            raise ScenarioError(f"disturbance.{where}[{i}]: unknown kind {kind!r}")
    if not parts:
        return lambda t: 0.0
    if len(parts) == 1:
        return parts[0]
    return lambda t: sum(p(t) for p in parts)


# ----------------------------------------------------------------------------------------------
# Observer discretisation (MODEL.md section 4, the zero-order hold of docs/paper.md)
# ----------------------------------------------------------------------------------------------


def expm(a: np.ndarray) -> np.ndarray:
    """exp(a) by scaling and squaring a Taylor series (a small matrix of moderate norm)."""
    norm = np.abs(a).sum(axis=0).max()
    s = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    a_s = a / 2.0**s
    result = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for k in range(1, 30):
        term = term @ a_s / k
        result = result + term
    for _ in range(s):
        result = result @ result
    return result


def eso_zoh(eta_a: float, eta_b: float, h: float) -> tuple[float, ...]:
    """(Phi00, Phi01, Gb0, Gy0, Phi10, Phi11, Gb1, Gy1) of one ESO channel over ``h``.

    The channel ``dz1 = b + z2 + eta_a (z1 - y)``, ``dz2 = eta_b (z1 - y)`` is
    ``dz = A z + B (b, y)``; with (b, y) held over the period, ``z+ = Phi z + Gamma (b, y)``
    where ``[Phi Gamma]`` is the top of ``exp([[A h, B h], [0, 0]])``.
    """
    a = np.array([[eta_a, 1.0], [eta_b, 0.0]])
    b = np.array([[1.0, -eta_a], [0.0, -eta_b]])
    m = np.zeros((4, 4))
    m[:2, :2] = a * h
    m[:2, 2:] = b * h
    e = expm(m)
    return tuple(float(v) for v in e[:2, :].ravel())


# ----------------------------------------------------------------------------------------------
# The closed loop
# ----------------------------------------------------------------------------------------------


def sat(x: float) -> float:
    """clamp(x, -1, 1)."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


def sgn(x: float) -> float:
    """The sign function with sgn(0) = 0."""
    return (x > 0.0) - (x < 0.0)


def simulate(sc: dict) -> tuple[np.ndarray, float]:
    """Run the scenario; return the rows (one per sample, COLUMNS) and the loop's wall time, s."""
    sim, pl, ref, obs = sc["simulation"], sc["plant"], sc["reference"], sc["observer"]
    h, substeps = float(sim["h"]), int(sim["substeps"])
    n = round(float(sim["duration"]) / h)
    m, g, kt, l = (float(pl[k]) for k in ("m", "g", "kt", "l"))
    ix, iy, iz = (float(pl[k]) for k in ("ix", "iy", "iz"))
    dist = sc["disturbance"]
    dx, dy, dz = (disturbance(dist[c], c) for c in ("x", "y", "z"))
    dphi, dth, dpsi = (disturbance(dist[c], c) for c in ("phi", "theta", "psi"))
    xd0, yd, zd, psid = (float(ref[k]) for k in ("x_d", "y_d", "z_d", "psi_d"))
    f_start, f_rate, f_max = (float(ref[k]) for k in ("force_start", "force_rate", "force_max"))
    pos, att = sc["cngftsm"]["position"], sc["cngftsm"]["attitude"]
    lam_p, gam_p, al_p, be_p = (float(pos[k]) for k in ("lambda", "gamma", "alpha", "beta"))
    pq_p, eps_p = pos["p"] / pos["q"], float(pos["epsilon"])
    lam_a, gam_a, al_a, be_a = (float(att[k]) for k in ("lambda", "gamma", "alpha", "beta"))
    pq_a, eps_a = att["p"] / att["q"], float(att["epsilon"])
    p00, p01, pb0, py0, p10, p11, pb1, py1 = eso_zoh(float(obs["eta1"]), float(obs["eta2"]), h)
    a00, a01, ab0, ay0, a10, a11, ab1, ay1 = eso_zoh(float(obs["eta3"]), float(obs["eta4"]), h)
    c_p, c_q, c_r = (iy - iz) / ix, (iz - ix) / iy, (ix - iy) / iz
    drag = kt / m

    def deriv(t, s, u1, u2, u3, u4):
        _, _, _, ph, th, ps, vx, vy, vz, p, q, r = s
        cph, sph = math.cos(ph), math.sin(ph)
        cth, sth = math.cos(th), math.sin(th)
        cps, sps = math.cos(ps), math.sin(ps)
        a = u1 / m
        return (
            vx, vy, vz, p, q, r,
            a * (cph * sth * cps + sph * sps) - drag * vx + dx(t),
            a * (cph * sth * sps - sph * cps) - drag * vy + dy(t),
            a * cph * cth - g - drag * vz + dz(t),
            c_p * q * r + l * u2 / ix + dphi(t),
            c_q * p * r + l * u3 / iy + dth(t),
            c_r * p * q + l * u4 / iz + dpsi(t),
        )  # fmt: skip

    def rk4(t, s, hs, u):
        k1 = deriv(t, s, *u)
        k2 = deriv(t + 0.5 * hs, [a + 0.5 * hs * b for a, b in zip(s, k1)], *u)
        k3 = deriv(t + 0.5 * hs, [a + 0.5 * hs * b for a, b in zip(s, k2)], *u)
        k4 = deriv(t + hs, [a + hs * b for a, b in zip(s, k3)], *u)
        return [
            a + hs / 6.0 * (b1 + 2.0 * (b2 + b3) + b4)
            for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)
        ]

    def position_law(e, de):
        """(s, v) of one CNGFTSM position channel (Table 2), e = actual - desired."""
        ae = abs(e)
        s = de + al_p * e + ae**pq_p * sgn(e) / be_p
        v = gam_p * s + lam_p * sat(s / eps_p) + al_p * de + pq_p * ae ** (pq_p - 1.0) * de / be_p
        return s, v

    def attitude_law(e, de):
        """(s, v) of one CNGFTSM attitude channel (Table 3); p/q = 1 makes it linear."""
        if pq_a == 1.0:
            s = de + al_a * e + e / be_a
            v = gam_a * s + lam_a * sat(s / eps_a) + al_a * de + de / be_a
        else:
            ae = abs(e)
            s = de + al_a * e + ae**pq_a * sgn(e) / be_a
            v = (
                gam_a * s
                + lam_a * sat(s / eps_a)
                + al_a * de
                + pq_a * ae ** (pq_a - 1.0) * de / be_a
            )
        return s, v

    init = sc["initial"]
    state = [float(init[k]) for k in COLUMNS[1:13]]
    z = [[0.0, 0.0] for _ in range(6)]  # ESO (z1, z2) of x, y, z, phi, theta, psi
    u_prev = (0.0, 0.0, 0.0, 0.0)
    rows = np.empty((n + 1, len(COLUMNS)))
    tilt_guard_hits = 0
    start = time.perf_counter()
    done = 0  # rows logged
    try:
        for k in range(n + 1):
            t = k * h
            x, y, zz, ph, th, ps, vx, vy, vz, p, q, r = state
            cph, sph = math.cos(ph), math.sin(ph)
            cth, sth = math.cos(th), math.sin(th)
            cps, sps = math.cos(ps), math.sin(ps)
            # 2. The observer, advanced from t_{k-1} to t_k (input and measurement held at t_k).
            if k > 0:
                a = u_prev[0] / m
                b_pos = (
                    a * (cph * sth * cps + sph * sps) - drag * vx,
                    a * (cph * sth * sps - sph * cps) - drag * vy,
                    a * cph * cth - drag * vz - g,
                )
                for i, (b, meas) in enumerate(zip(b_pos, (vx, vy, vz))):
                    z1, z2 = z[i]
                    z[i] = [p00 * z1 + p01 * z2 + pb0 * b + py0 * meas,
                            p10 * z1 + p11 * z2 + pb1 * b + py1 * meas]  # fmt: skip
                b_att = (l * u_prev[1] / ix, l * u_prev[2] / iy, l * u_prev[3] / iz)
                for j, (b, meas) in enumerate(zip(b_att, (p, q, r))):
                    z1, z2 = z[3 + j]
                    z[3 + j] = [a00 * z1 + a01 * z2 + ab0 * b + ay0 * meas,
                                a10 * z1 + a11 * z2 + ab1 * b + ay1 * meas]  # fmt: skip
            dh = (z[0][1], z[1][1], z[2][1])
            lh = (z[3][1], z[4][1], z[5][1])
            # 3. The law.
            force_mode = t >= f_start
            f_d = min(f_rate * (t - f_start), f_max) if force_mode else 0.0
            s_z, v_z = position_law(zz - zd, vz)
            s_y, v_y = position_law(y - yd, vy)
            u_z = drag * vz + g - (dh[2] + v_z)
            u_y = drag * vy - (dh[1] + v_y)
            tilt = cph * cth
            if tilt < 1e-3:
                tilt = 1e-3
                tilt_guard_hits += 1
            u1 = m * u_z / tilt
            phi_d = math.asin(sat(-m * u_y / u1))
            if force_mode:
                s_x = 0.0
                theta_d = math.atan(f_d / (m * g))
                u_x = u1 * math.cos(phi_d) * math.sin(theta_d) / m
            else:
                s_x, v_x = position_law(x - xd0, vx)
                u_x = drag * vx - (dh[0] + v_x)
                theta_d = math.asin(sat(m * u_x / (u1 * math.cos(phi_d))))
            s_ph, v_ph = attitude_law(ph - phi_d, p)
            s_th, v_th = attitude_law(th - theta_d, q)
            s_ps, v_ps = attitude_law(ps - psid, r)
            u2 = -(lh[0] + v_ph) * ix / l
            u3 = -(lh[1] + v_th) * iy / l
            u4 = -(lh[2] + v_ps) * iz / l
            rows[k] = (
                t, x, y, zz, ph, th, ps, vx, vy, vz, p, q, r,
                u1, u2, u3, u4, u_x, u_y, u_z, phi_d, theta_d,
                m * g * math.tan(th), f_d, u1 * (cph * sth * cps + sph * sps),
                dx(t), dy(t), dz(t), dh[0], dh[1], dh[2],
                c_p * q * r + dphi(t), c_q * p * r + dth(t), c_r * p * q + dpsi(t),
                lh[0], lh[1], lh[2],
                s_x, s_y, s_z, s_ph, s_th, s_ps,
            )  # fmt: skip
            done = k + 1
            u_prev = (u1, u2, u3, u4)
            # 4. The plant over [t_k, t_k + h] with the command held.
            if k < n:
                hs = h / substeps
                for i in range(substeps):
                    state = rk4(t + i * hs, state, hs, u_prev)
    except (ValueError, OverflowError, ZeroDivisionError):
        # A diverging state (inf, NaN, a zero thrust) reached a math function: the run ends
        # here, the rows from this sample on are NaN.
        rows[done:] = np.nan
        rows[done:, 0] = np.arange(done, n + 1) * h
    elapsed = time.perf_counter() - start
    if tilt_guard_hits:
        print(f"tilt guard used at {tilt_guard_hits} samples", file=sys.stderr)
    return rows, elapsed


# ----------------------------------------------------------------------------------------------
# Metrics (MODEL.md section 8), vectorised over the rows
# ----------------------------------------------------------------------------------------------


def first_after_last_bad(t: np.ndarray, bad: np.ndarray) -> float | None:
    """The first time after which ``bad`` never holds again (None if the last one is bad)."""
    if len(t) == 0:
        return None
    idx = np.flatnonzero(bad)
    if len(idx) == 0:
        return float(t[0])
    last = idx[-1]
    return float(t[last + 1]) if last + 1 < len(t) else None


def best_delay(t, est, truth, start, max_delay, h):
    """The whole-sample lag tau <= max_delay minimising sum (est(t) - truth(t - tau))^2, t >= start."""
    first = int(np.argmax(t >= start))
    lags = min(round(max_delay / h), first)
    e = est[first:]
    sse = [np.sum((e - truth[first - lag : len(truth) - lag]) ** 2) for lag in range(lags + 1)]
    return int(np.argmin(sse)) * h


def wmax(v: np.ndarray, mask: np.ndarray) -> float | None:
    """max of ``v`` over the rows of ``mask`` (None if the run never reached the window)."""
    return float(v[mask].max()) if mask.any() else None


def mean3(vals: list[float | None]) -> float | None:
    """The mean of three window values, None unless all three windows were reached."""
    return None if any(v is None for v in vals) else float(np.mean(vals))


def metrics(rows: np.ndarray, sc: dict) -> dict:
    """The numbers `amsim simulate` prints for one run (None: a window the run never reached)."""
    cfg, ref, h = sc["metrics"], sc["reference"], float(sc["simulation"]["h"])
    c = {name: rows[:, i] for name, i in COL.items()}
    t = c["t"]
    ex, ey, ez = c["x"] - ref["x_d"], c["y"] - ref["y_d"], c["z"] - ref["z_d"]
    e3 = np.sqrt(ex**2 + ey**2 + ez**2)
    eyz = np.sqrt(ey**2 + ez**2)
    a0, t0, s0, sl = (
        cfg[k] for k in ("approach_start", "tracking_start", "stable_start", "stable_late_start")
    )
    win = {
        "approach": (t >= a0) & (t < t0),
        "tracking": (t >= t0) & (t < s0),
        "stable": t >= s0,
        "stable_late": t >= sl,
    }
    before = t < t0
    settle = {}
    for band in cfg["settle_bands"]:
        settle[band] = {
            name: first_after_last_bad(t[before], ~(np.abs(e)[before] <= band))
            for name, e in (("x", ex), ("y", ey), ("z", ez), ("xyz", e3))
        }
    arm = cfg["arm_length"]
    ferr = np.abs(c["F"] - c["F_d"])
    after = t >= t0
    bad_f = ~(ferr[after] <= cfg["force_tolerance"] * np.abs(c["F_d"][after]))
    y = c["y"]
    half_p2p = {
        w: (0.5 * float(np.nanmax(y[m]) - np.nanmin(y[m])) if m.any() else None)
        for w, m in win.items()
    }
    eymax = {w: wmax(np.abs(ey), m) for w, m in win.items()}
    late = win["stable_late"]
    rho = {w: wmax(e3 if w == "approach" else eyz, m) for w, m in win.items()}
    est_d = [(c[f"Dhat_{a}_m"], c[f"D{a}_m"]) for a in ("x", "y", "z")]
    est_l = [(c[f"Lhat_{a}"], c[f"L_{a}"]) for a in ("phi", "theta", "psi")]
    reached = bool(late.any())

    def per_channel(pairs, f):
        return [f(e, tr) for e, tr in pairs] if reached else None

    def delay(e, tr):
        return best_delay(t, e, tr, sl, cfg["max_delay"], h)

    band0 = cfg["settle_bands"][0]
    return {
        "settle": {str(b): v for b, v in settle.items()},
        "rho_max": {w: (None if v is None else v / arm) for w, v in rho.items()},
        "force": {
            "settle_time": first_after_last_bad(t[after], bad_f),
            "max_error_tracking": wmax(ferr, win["tracking"]),
            "max_error_stable": wmax(ferr, win["stable"]),
            "max_error_stable_late": wmax(ferr, late),
        },
        "figure10_y": {
            "convergence": settle[band0]["y"],
            "anti_interference": mean3([eymax[w] for w in ("approach", "tracking", "stable")]),
            "anti_interference_late": mean3(
                [eymax[w] for w in ("approach", "tracking", "stable_late")]
            ),
            "stability": mean3([half_p2p[w] for w in ("approach", "tracking", "stable")]),
            "stability_late": mean3([half_p2p[w] for w in ("approach", "tracking", "stable_late")]),
        },
        "observer": {
            "max_error_d_stable_late": per_channel(est_d, lambda e, tr: wmax(np.abs(e - tr), late)),
            "max_error_l_stable_late": per_channel(est_l, lambda e, tr: wmax(np.abs(e - tr), late)),
            "delay_d": per_channel(est_d, delay),
            "delay_l": per_channel(est_l, delay),
        },
    }


def print_table(m: dict) -> None:
    """The metrics in the layout of `amsim simulate`'s two tables ("-": window not reached)."""
    f10, rho, force, o = m["figure10_y"], m["rho_max"], m["force"], m["observer"]

    def f(v, width, digits):
        return f"{'-':>{width}}" if v is None else f"{v:>{width}.{digits}f}"

    def z(key):
        return None if o[key] is None else o[key][2]

    print("Figure 10 indices on y (numpy baseline):")
    print("convergence [s]  anti-interference [m]  stability [m]  (21-50 s) anti-int. [m]  "
          "stability [m]")  # fmt: skip
    print(f"{f(f10['convergence'], 15, 3)}  {f(f10['anti_interference'], 21, 5)}  "
          f"{f(f10['stability'], 13, 5)}  {f(f10['anti_interference_late'], 22, 5)}  "
          f"{f(f10['stability_late'], 13, 5)}")  # fmt: skip
    print("rho 3-10s  rho 10-20s  rho 21-50s  F ±5% from [s]  |F-Fd| 20-50s [N]  "
          "ESO z err [m/s²]  delay [s]")  # fmt: skip
    print(f"{f(rho['approach'], 9, 4)}  {f(rho['tracking'], 10, 4)}  "
          f"{f(rho['stable_late'], 10, 4)}  {f(force['settle_time'], 14, 3)}  "
          f"{f(force['max_error_stable'], 17, 4)}  {f(z('max_error_d_stable_late'), 16, 4)}  "
          f"{f(z('delay_d'), 9, 3)}")  # fmt: skip


def main(argv: list[str]) -> int:
    """Command-line entry point; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, help="TOML overlaid on the paper scenario")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--dump", type=Path, help="write every N-th row to this CSV")
    ap.add_argument("--dump-every", type=int, default=100, metavar="N")
    ap.add_argument("--json", action="store_true", help="print metrics and loop time as JSON")
    ap.add_argument("--quiet", action="store_true", help="print nothing")
    args = ap.parse_args(argv)
    try:
        sc = load_scenario(args.scenario, args.set)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if args.dump_every < 1:
        print(f"error: --dump-every {args.dump_every}: must be >= 1", file=sys.stderr)
        return 1
    rows, loop_s = simulate(sc)
    finite = np.all(np.isfinite(rows[:, 1:]), axis=1)
    if not finite.all():
        bad = int(np.argmax(~finite))
        print(f"error: the run diverged at t = {rows[bad, 0]} s", file=sys.stderr)
        return 1
    m = metrics(rows, sc)
    if args.dump is not None:
        np.savetxt(
            args.dump,
            rows[:: args.dump_every],
            delimiter=",",
            header=",".join(COLUMNS),
            comments="",
            fmt="%.17g",
        )
    if args.json:
        print(json.dumps({"loop_seconds": loop_s, "rows": len(rows), "metrics": m}))
    elif not args.quiet:
        print_table(m)
        print(f"loop: {len(rows)} rows in {loop_s:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
