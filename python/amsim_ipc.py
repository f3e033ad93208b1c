"""amsim_ipc — join an `amsim run` from Python through the official iceoryx2 wheel.

The published contract of the IPC plant (docs/ipc-protocol.md), for Python:

- the payloads as `ctypes.Structure`s with the `type_name()` iceoryx2 matches on, field for
  field the `#[repr(C)]` types of ipc/src/payload.rs (ipc/tests/contract.rs checks sizes,
  alignments, offsets and type names against the Rust types);
- `config()`: the iceoryx2 configuration of a run's domain (prefix and root path);
- `Session`: a node in the domain, the services opened by name, and the protocol as small
  functions — `join()` (status board, phase starting), `ready()`, `wait_for_go()`,
  `should_stop()`, `set_done()`, `finish()` — for a process that plays a role
  (`amsim run --external ROLE`), and `telemetry()` for a tap.

Requires `iceoryx2==0.10.0` (the version amsim is built with; scripts/python-env.sh pins it).
"""

import ctypes
import decimal
import json
import math
import os
import time
from ctypes import c_double, c_int32, c_uint8, c_uint32, c_uint64

import iceoryx2 as iox2

#: The layout version of every payload (its first field).
LAYOUT_VERSION = 1
#: The iceoryx2 version amsim is built with.
ICEORYX2_VERSION = "0.10.0"
#: Columns of a CSV row (MODEL.md §9).
NUM_COLUMNS = 45
#: The CSV columns, in order.
COLUMNS = (
    "t x y z phi theta psi vx vy vz p q r U1 U2 U3 U4 ux_cmd uy_cmd uz_cmd phi_d theta_d F F_d "
    "Fx_thrust Dx_m Dy_m Dz_m Dhat_x_m Dhat_y_m Dhat_z_m L_phi L_theta L_psi Lhat_phi "
    "Lhat_theta Lhat_psi s_x s_y s_z s_phi s_theta s_psi F_meas F_contact"
).split()

MEASUREMENT = "amsim/measurement"
ESTIMATE = "amsim/estimate"
COMMAND = "amsim/command"
CONTROL = "amsim/control"
TELEMETRY = "amsim/telemetry"
PROGRESS = "amsim/progress"
ROLES = ("plant", "observer", "controller")

#: Event ids on a wake service.
EVENT_DATA = 0
EVENT_CONTROL = 1
#: The key of the single entry of every blackboard.
BLACKBOARD_KEY = 0

PHASE_STARTING = 0
PHASE_READY = 1
PHASE_RUNNING = 2
PHASE_STOPPING = 3
PHASE_DONE = 4
PHASE_FAILED = 5

#: Start of a named domain's prefix (`amsim-NAME_`).
NAMED_STEM = "amsim-"


def wake(service):
    """The event service paired with the pub/sub service `service`."""
    return service + "/wake"


def status(role):
    """The status blackboard of `role`."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r} (one of {', '.join(ROLES)})")
    return "amsim/status/" + role


def input_of(role):
    """The pub/sub service whose wake service `role` blocks on."""
    return {"plant": COMMAND, "observer": MEASUREMENT, "controller": ESTIMATE}[role]


class WireCommand(ctypes.Structure):
    """A command in wire form."""

    _fields_ = [("u", c_double * 4), ("virt", c_double * 3)]

    @staticmethod
    def type_name():
        return "amsim::WireCommand"


class MeasurementMsg(ctypes.Structure):
    """Plant -> observer, controller: the measurement of sample k."""

    _fields_ = [
        ("layout", c_uint32),
        ("_pad", c_uint32),
        ("k", c_uint64),
        ("t", c_double),
        ("state", c_double * 12),
        ("force", c_double),
        ("applied", WireCommand),
        ("sent_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "amsim::MeasurementMsg"


class EstimateMsg(ctypes.Structure):
    """Observer -> controller: the estimates at sample k."""

    _fields_ = [
        ("layout", c_uint32),
        ("_pad", c_uint32),
        ("k", c_uint64),
        ("t", c_double),
        ("d_m", c_double * 3),
        ("l", c_double * 3),
        ("meas_sent_ns", c_uint64),
        ("obs_recv_ns", c_uint64),
        ("sent_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "amsim::EstimateMsg"


class CommandMsg(ctypes.Structure):
    """Controller -> plant: the command for sample k (and what the plant logs with it)."""

    _fields_ = [
        ("layout", c_uint32),
        ("_pad0", c_uint32),
        ("k", c_uint64),
        ("t", c_double),
        ("command", WireCommand),
        ("d_m", c_double * 3),
        ("l", c_double * 3),
        ("ref_pos", c_double * 3),
        ("ref_psi_force_rate", c_double * 3),
        ("force_mode", c_uint8),
        ("law_diverged", c_uint8),
        ("_pad", c_uint8 * 6),
        ("desired_angles", c_double * 2),
        ("s", c_double * 6),
        ("chain_ns", c_uint64 * 3),
        ("ctl_recv_ns", c_uint64),
        ("sent_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "amsim::CommandMsg"


class ControlMsg(ctypes.Structure):
    """Orchestrator -> all (blackboard `amsim/control`)."""

    _fields_ = [("layout", c_uint32), ("phase", c_uint32), ("t0_ns", c_uint64)]

    @staticmethod
    def type_name():
        return "amsim::ControlMsg"


class StatusMsg(ctypes.Structure):
    """A node -> orchestrator (blackboard `amsim/status/<role>`)."""

    _fields_ = [
        ("layout", c_uint32),
        ("phase", c_uint32),
        ("done", c_uint64),
        ("pid", c_uint64),
        ("cpu", c_int32),
        ("fifo", c_int32),
        ("stalls", c_uint64),
        ("stall_longest_ns", c_uint64),
        ("stall_longest_end_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "amsim::StatusMsg"


class TelemetryMsg(ctypes.Structure):
    """Plant -> taps (`amsim/telemetry`): one whole CSV row."""

    _fields_ = [
        ("layout", c_uint32),
        ("columns", c_uint32),
        ("k", c_uint64),
        ("row", c_double * NUM_COLUMNS),
    ]

    @staticmethod
    def type_name():
        return "amsim::TelemetryMsg"


class ProgressMsg(ctypes.Structure):
    """Plant -> anyone (blackboard `amsim/progress`): counters and latency so far (ns),
    refreshed at most every 100 ms; layout 0 if the plant never wrote it."""

    _fields_ = [
        ("layout", c_uint32),
        ("_pad", c_uint32),
        ("done", c_uint64),
        ("deadline_misses", c_uint64),
        ("late_commands", c_uint64),
        ("latency_count", c_uint64),
        ("latency_p50_ns", c_uint64),
        ("latency_p99_ns", c_uint64),
        ("latency_p999_ns", c_uint64),
        ("latency_max_ns", c_uint64),
        ("updated_ns", c_uint64),
    ]

    @staticmethod
    def type_name():
        return "amsim::ProgressMsg"


#: Every payload type, by type name.
PAYLOADS = {
    t.type_name(): t
    for t in (
        WireCommand,
        MeasurementMsg,
        EstimateMsg,
        CommandMsg,
        ControlMsg,
        StatusMsg,
        TelemetryMsg,
        ProgressMsg,
    )
}


class ProtocolError(RuntimeError):
    """A message or a run that does not follow the protocol."""


def roots_dir():
    """Where amsim puts its domains' roots (`$TMPDIR/amsim-iceoryx2`, like Rust's temp_dir)."""
    return os.path.join(os.environ.get("TMPDIR") or "/tmp", "amsim-iceoryx2")


def named_domain(name):
    """(prefix, root_path) of the named domain `name` (`amsim run --domain NAME`)."""
    stem = NAMED_STEM + name
    return stem + "_", os.path.join(roots_dir(), stem) + "/"


def domain_info_file(name):
    """Where a live named domain publishes its domain.json (`$TMPDIR/amsim-iceoryx2/amsim-NAME.json`)."""
    return os.path.join(roots_dir(), NAMED_STEM + name + ".json")


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_domain_file(path, timeout=30.0):
    """Read a domain.json (`DIR/domain.json` or `domain_info_file(name)`), waiting up to
    `timeout` s for one whose orchestrator is alive; checks the versions."""
    deadline = time.monotonic() + timeout
    while True:
        d = None
        try:
            with open(path, encoding="utf-8") as f:
                d = json.load(f)
        except (OSError, ValueError):
            pass
        if d is not None and _alive(int(d.get("owner_pid", 0)) or -1):
            break
        if time.monotonic() > deadline:
            raise ProtocolError(f"no live run's {path} appeared within {timeout} s")
        time.sleep(0.01)
    if d.get("layout_version") != LAYOUT_VERSION:
        raise ProtocolError(
            f"{path}: layout version {d.get('layout_version')}, this module speaks {LAYOUT_VERSION}"
        )
    if d.get("iceoryx2_version") != ICEORYX2_VERSION:
        raise ProtocolError(
            f"{path}: iceoryx2 {d.get('iceoryx2_version')}, this module is for {ICEORYX2_VERSION}"
        )
    return d


def config(domain=None, prefix=None, root_path=None):
    """The iceoryx2 config of a run's domain: by name (`domain`), or an explicit prefix and
    root path (as in domain.json)."""
    if domain is not None:
        prefix, root_path = named_domain(domain)
    if prefix is None or root_path is None:
        raise ValueError("give a domain name, or both prefix and root_path")
    if not root_path.endswith("/"):
        root_path += "/"
    c = iox2.config.default()
    c.global_cfg.prefix = iox2.FileName.new(prefix)
    c.global_cfg.root_path = iox2.Path.new(root_path)
    return c


def _retry(what, fn, timeout):
    """Call `fn` until it succeeds (the orchestrator may not have created the service yet)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return fn()
        except Exception as e:  # iceoryx2 raises its own error types
            if time.monotonic() > deadline:
                raise ProtocolError(f"{what}: {e!r} after {timeout} s") from e
            time.sleep(0.01)


class Session:
    """One outside process in a run's domain: its iceoryx2 node and the protocol."""

    def __init__(self, domain=None, domain_file=None, timeout=30.0, name="external"):
        """Join the domain named `domain` (or the one a `domain_file` describes), waiting up
        to `timeout` s for its run to appear."""
        if domain_file is None:
            if domain is None:
                raise ValueError("give a domain name or a domain.json")
            domain_file = domain_info_file(domain)
        d = read_domain_file(domain_file, timeout)
        cfg = config(prefix=d["prefix"], root_path=d["root_path"])
        #: The run's domain.json (mode, sample time, samples, scenario TOML, services...).
        self.info = d
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.timeout = timeout
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(name))
            .config(cfg)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        self._keep = []
        self._control = None
        self._status = None
        self._current = None

    # --- services -----------------------------------------------------------------------

    def _service(self, name):
        return self.node.service_builder(iox2.ServiceName.new(name))

    def subscriber(self, service, payload, buffer_size=None):
        """A subscriber of the pub/sub `service` with `payload` (waits for the service)."""
        ps = _retry(
            f"opening {service}",
            lambda: self._service(service).publish_subscribe(payload).open(),
            self.timeout,
        )
        b = ps.subscriber_builder()
        if buffer_size is not None:
            b = b.buffer_size(buffer_size)
        sub = b.create()
        self._keep.append(ps)
        return sub

    def publisher(self, service, payload):
        """The publisher of the pub/sub `service` (one per service: the role's own output)."""
        ps = _retry(
            f"opening {service}",
            lambda: self._service(service).publish_subscribe(payload).open(),
            self.timeout,
        )
        self._keep.append(ps)
        return ps.publisher_builder().create()

    def notifier(self, service):
        """A notifier on the wake service of `service` (ring EVENT_DATA after each send)."""
        ev = _retry(
            f"opening {wake(service)}",
            lambda: self._service(wake(service)).event().open(),
            self.timeout,
        )
        self._keep.append(ev)
        return ev.notifier_builder().create()

    def listener(self, service):
        """A listener on the wake service of `service` (EVENT_DATA: new data; EVENT_CONTROL:
        the control board changed)."""
        ev = _retry(
            f"opening {wake(service)}",
            lambda: self._service(wake(service)).event().open(),
            self.timeout,
        )
        self._keep.append(ev)
        return ev.listener_builder().create()

    def telemetry(self, buffer_size=None):
        """A tap: a subscriber of `amsim/telemetry` (TelemetryMsg rows; poll it)."""
        return self.subscriber(TELEMETRY, TelemetryMsg, buffer_size)

    def _board(self, name):
        bb = _retry(
            f"opening {name}",
            lambda: self._service(name).blackboard_opener(c_uint64).open(),
            self.timeout,
        )
        self._keep.append(bb)
        return bb

    # --- protocol -----------------------------------------------------------------------

    def control(self):
        """The orchestrator's latest ControlMsg."""
        if self._control is None:
            bb = self._board(CONTROL)
            reader = bb.reader_builder().create()
            self._keep.append(reader)
            self._control = reader.entry(c_uint64(BLACKBOARD_KEY), ControlMsg)
        return self._control.get().decode_as(ControlMsg)

    def join(self, role):
        """Take `role`'s status board and report phase starting with this pid (the
        orchestrator sees the outside process from here on)."""
        bb = self._board(status(role))
        writer = bb.writer_builder().create()
        self._keep.append(writer)
        self._status = writer.entry(c_uint64(BLACKBOARD_KEY), StatusMsg)
        self._current = StatusMsg(
            layout=LAYOUT_VERSION, phase=PHASE_STARTING, done=0, pid=os.getpid(), cpu=-1, fifo=0
        )
        self._status.update_with_copy(self._current)
        self.control()

    def set_phase(self, phase):
        """Publish this process's phase."""
        self._current.phase = phase
        self._status.update_with_copy(self._current)

    def set_done(self, done):
        """Publish progress: samples completed (last sample index + 1)."""
        self._current.done = done
        self._status.update_with_copy(self._current)

    def ready(self):
        """Report ready: every port of the role exists (open them all before this)."""
        self.set_phase(PHASE_READY)

    def wait_for_go(self, timeout=None):
        """Block until the orchestrator says go (True) or stop (False); raises on timeout."""
        timeout = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        while True:
            phase = self.control().phase
            if phase == PHASE_RUNNING:
                self.set_phase(PHASE_RUNNING)
                return True
            if phase == PHASE_STOPPING:
                return False
            if time.monotonic() > deadline:
                raise ProtocolError(f"no go from the orchestrator within {timeout} s")
            time.sleep(0.001)

    def should_stop(self):
        """Whether the orchestrator said stop (the stop rule: end at once, normally)."""
        return self.control().phase == PHASE_STOPPING

    def finish(self, ok=True):
        """Publish the final phase: done or failed."""
        if self._status is not None:
            self.set_phase(PHASE_DONE if ok else PHASE_FAILED)


def take(subscriber, payload):
    """The oldest unread sample of `subscriber` as a copy of type `payload`, or None."""
    sample = subscriber.receive()
    if sample is None:
        return None
    msg = payload.from_buffer_copy(ctypes.string_at(sample.payload_ptr, ctypes.sizeof(payload)))
    sample.delete()
    return msg


def send(publisher, notifier, msg):
    """Publish `msg` and ring EVENT_DATA on the service's wake service (a publisher alone
    wakes nobody)."""
    publisher.send_copy(msg)
    notifier.notify_with_custom_event_id(iox2.EventId.new(EVENT_DATA))


def check_layout(msg, what):
    """Raise ProtocolError unless `msg.layout` is LAYOUT_VERSION."""
    if msg.layout != LAYOUT_VERSION:
        raise ProtocolError(
            f"{what} has layout version {msg.layout}, this module speaks {LAYOUT_VERSION}"
        )


def now_ns():
    """CLOCK_MONOTONIC, ns (the clock of every timestamp in the payloads)."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def format_number(x):
    """A float as amsim's CSV writes it (src/csv.rs, zmij): the shortest digits that read back
    to the same double (Python's repr digits, ties included), positional for magnitudes in [1e-5, 1e16)
    (`0.00001`, `123.5`, `5`), exponent form outside (`1.5e-7`, `2.5e+16`), `-0` for negative
    zero, `NaN`, `inf`, `-inf`."""
    if x != x:
        return "NaN"
    if x in (float("inf"), float("-inf")):
        return "inf" if x > 0 else "-inf"
    if x == 0.0:
        return "-0" if math.copysign(1.0, x) < 0 else "0"
    neg = x < 0
    mag = -x if neg else x
    with decimal.localcontext() as ctx:
        ctx.prec = 2000  # exact for every double
        d = decimal.Decimal(repr(mag)).normalize()
        if decimal.Decimal("1e-5") <= d < decimal.Decimal("1e16"):
            text = format(d, "f")
        else:
            _, digits, exp = d.as_tuple()
            digits = "".join(map(str, digits))
            sci = len(digits) - 1 + exp
            mantissa = digits[0] + ("." + digits[1:] if len(digits) > 1 else "")
            text = f"{mantissa}e{'+' if sci >= 0 else '-'}{abs(sci)}"
    return ("-" if neg else "") + text


def csv_header():
    """The header line of amsim's CSV (without the newline)."""
    return ",".join(COLUMNS)


def csv_line(row):
    """One CSV line (without the newline) of a TelemetryMsg row, as amsim writes it."""
    return ",".join(format_number(v) for v in row)
