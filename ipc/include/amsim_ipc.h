/*
 * amsim_ipc.h — the published contract of `amsim run` over iceoryx2 (C99, usable from C++).
 *
 * The payloads exchanged on the run's services, field for field the `#[repr(C)]` types of
 * ipc/src/payload.rs (ipc/tests/contract.rs compiles a program against this header and checks
 * every size, alignment, offset and type name against the Rust types). The protocol —
 * services, QoS, event ids, blackboard keys, phases, handshake, sample-index matching, the
 * stop rule and the clock — is docs/ipc-protocol.md.
 *
 * Every payload starts with a layout version: write AMSIM_LAYOUT_VERSION, and refuse a
 * message whose `layout` differs.
 */
#ifndef AMSIM_IPC_H
#define AMSIM_IPC_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The layout version of every payload (its first field). */
#define AMSIM_LAYOUT_VERSION 1u
/* iceoryx2 version amsim is built with (ipc service type). */
#define AMSIM_ICEORYX2_VERSION "0.10.0"

/* Service names. */
#define AMSIM_SERVICE_MEASUREMENT "amsim/measurement"
#define AMSIM_SERVICE_ESTIMATE "amsim/estimate"
#define AMSIM_SERVICE_COMMAND "amsim/command"
#define AMSIM_SERVICE_CONTROL "amsim/control"
#define AMSIM_SERVICE_TELEMETRY "amsim/telemetry"
#define AMSIM_SERVICE_PROGRESS "amsim/progress"
#define AMSIM_SERVICE_STATUS_PLANT "amsim/status/plant"
#define AMSIM_SERVICE_STATUS_OBSERVER "amsim/status/observer"
#define AMSIM_SERVICE_STATUS_CONTROLLER "amsim/status/controller"
/* The event service paired with a pub/sub service: "<service>/wake". */
#define AMSIM_WAKE_SUFFIX "/wake"

/* Event ids on a wake service. */
#define AMSIM_EVENT_DATA 0u
#define AMSIM_EVENT_CONTROL 1u
/* The key (u64) of the single entry of every blackboard. */
#define AMSIM_BLACKBOARD_KEY 0u

/* Phases of the control and status blackboards. */
#define AMSIM_PHASE_STARTING 0u
#define AMSIM_PHASE_READY 1u
#define AMSIM_PHASE_RUNNING 2u
#define AMSIM_PHASE_STOPPING 3u
#define AMSIM_PHASE_DONE 4u
#define AMSIM_PHASE_FAILED 5u

/* Columns of a CSV row (MODEL.md §9) in a telemetry message. */
#define AMSIM_NUM_COLUMNS 45

/* A command in wire form. Type name "amsim::WireCommand". */
typedef struct amsim_wire_command {
    double u[4];    /* [U1, U2, U3, U4], N and N·m */
    double virt[3]; /* virtual inputs [u_x, u_y, u_z], m/s² */
} amsim_wire_command;

/* Plant -> observer, controller: the measurement of sample k. "amsim::MeasurementMsg". */
typedef struct amsim_measurement_msg {
    uint32_t layout; /* AMSIM_LAYOUT_VERSION */
    uint32_t _pad;
    uint64_t k;        /* sample index */
    double t;          /* t_k = k·h, s */
    double state[12];  /* x y z phi theta psi vx vy vz p q r */
    double force;      /* the board sensor's F_meas, N */
    amsim_wire_command applied; /* the command held over [t_{k-1}, t_k] */
    uint64_t sent_ns;  /* CLOCK_MONOTONIC, ns */
} amsim_measurement_msg;

/* Observer -> controller: the estimates at sample k. "amsim::EstimateMsg". */
typedef struct amsim_estimate_msg {
    uint32_t layout;
    uint32_t _pad;
    uint64_t k;
    double t;
    double d_m[3];         /* D̂/m of x, y, z, m/s² */
    double l[3];           /* L̂ of phi, theta, psi, rad/s² */
    uint64_t meas_sent_ns; /* sent_ns of the measurement it answers */
    uint64_t obs_recv_ns;  /* when the observer woke with it */
    uint64_t sent_ns;      /* when this was published */
} amsim_estimate_msg;

/* Controller -> plant: the command for sample k. "amsim::CommandMsg". */
typedef struct amsim_command_msg {
    uint32_t layout;
    uint32_t _pad0;
    uint64_t k; /* must be the k of the measurement it answers (lockstep: else rejected) */
    double t;
    amsim_wire_command command; /* held over [t_k, t_k + h] */
    double d_m[3];              /* estimates the law used (logged) */
    double l[3];
    double ref_pos[3];            /* x_d, y_d, z_d (logged) */
    double ref_psi_force_rate[3]; /* psi_d, F_d, dF_d/dt (logged) */
    uint8_t force_mode;           /* 1 if the x channel is in force mode */
    uint8_t law_diverged;         /* 1 if the sender's own law computed a non-finite command */
    uint8_t _pad[6];
    double desired_angles[2]; /* phi_d, theta_d (logged) */
    double s[6];              /* sliding variables (logged; 0 if none) */
    uint64_t chain_ns[3];     /* measurement sent, observer woke, estimate sent */
    uint64_t ctl_recv_ns;     /* when the controller woke with the estimate */
    uint64_t sent_ns;         /* when this was published */
} amsim_command_msg;

/* Orchestrator -> all (blackboard amsim/control, key 0). "amsim::ControlMsg". */
typedef struct amsim_control_msg {
    uint32_t layout; /* 0 until the orchestrator first wrote it */
    uint32_t phase;  /* AMSIM_PHASE_STARTING, _RUNNING (go) or _STOPPING */
    uint64_t t0_ns;
} amsim_control_msg;

/* A node -> orchestrator (blackboard amsim/status/<role>, key 0). "amsim::StatusMsg". */
typedef struct amsim_status_msg {
    uint32_t layout;
    uint32_t phase; /* the node's phase */
    uint64_t done;  /* samples completed (last sample index + 1) */
    uint64_t pid;
    int32_t cpu;  /* -1 if not pinned */
    int32_t fifo; /* 0 if none */
    uint64_t stalls;               /* the node's own stalls so far (docs/ipc-protocol.md) */
    uint64_t stall_longest_ns;     /* its longest stall */
    uint64_t stall_longest_end_ns; /* when that ended, CLOCK_MONOTONIC ns */
} amsim_status_msg;

/* Plant -> taps (amsim/telemetry): one whole CSV row. "amsim::TelemetryMsg". */
typedef struct amsim_telemetry_msg {
    uint32_t layout;
    uint32_t columns; /* AMSIM_NUM_COLUMNS */
    uint64_t k;
    double row[AMSIM_NUM_COLUMNS]; /* in CSV column order */
} amsim_telemetry_msg;

/* Plant -> anyone (blackboard amsim/progress, key 0): counters and latency so far, refreshed at
 * most every 100 ms; layout 0 if the plant never wrote it. "amsim::ProgressMsg". */
typedef struct amsim_progress_msg {
    uint32_t layout;
    uint32_t _pad;
    uint64_t done;            /* rows logged */
    uint64_t deadline_misses; /* realtime */
    uint64_t late_commands;   /* realtime */
    uint64_t latency_count;   /* sensor-to-actuator latencies recorded */
    uint64_t latency_p50_ns;
    uint64_t latency_p99_ns;
    uint64_t latency_p999_ns;
    uint64_t latency_max_ns;
    uint64_t updated_ns; /* CLOCK_MONOTONIC ns of the write */
} amsim_progress_msg;

/* The iceoryx2 type names (as given to the service builder). */
#define AMSIM_TYPE_WIRE_COMMAND "amsim::WireCommand"
#define AMSIM_TYPE_MEASUREMENT "amsim::MeasurementMsg"
#define AMSIM_TYPE_ESTIMATE "amsim::EstimateMsg"
#define AMSIM_TYPE_COMMAND "amsim::CommandMsg"
#define AMSIM_TYPE_CONTROL "amsim::ControlMsg"
#define AMSIM_TYPE_STATUS "amsim::StatusMsg"
#define AMSIM_TYPE_TELEMETRY "amsim::TelemetryMsg"
#define AMSIM_TYPE_PROGRESS "amsim::ProgressMsg"

#ifdef __cplusplus
}
#endif

#endif /* AMSIM_IPC_H */
