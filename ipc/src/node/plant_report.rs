//! What the plant node reports at the end of a run (`plant-report.json`, merged into
//! `run.json` by the orchestrator), and the latency histograms it fills.

use crate::payload::CommandMsg;
use crate::role::Role;
use crate::stats::{Latency, Summary};
use serde::{Deserialize, Serialize};

/// Latency distributions of one run, µs.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Latencies {
    /// Measurement published → command received by the plant (the full loop).
    pub sensor_to_actuator: Summary,
    /// Hop plant → observer (publish to wake-up).
    pub plant_to_observer: Summary,
    /// Observer wake-up → estimate published.
    pub observer_compute: Summary,
    /// Hop observer → controller.
    pub observer_to_controller: Summary,
    /// Controller wake-up → command published.
    pub controller_compute: Summary,
    /// Hop controller → plant.
    pub controller_to_plant: Summary,
    /// Realtime: how late the plant woke for each release.
    pub release_jitter: Summary,
}

/// A command the plant refused: outside the envelope (docs/ipc-protocol.md, "Command
/// envelope"), or non-finite without coming from the sender's control law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BadCommand {
    /// The node that sent it (the only publisher of the command service).
    pub from: Role,
    /// The sample it was for (not logged: the run ends before it).
    pub sample: u64,
    /// Its time, s.
    pub t: f64,
    /// The first input outside the envelope (`U1` … `U4`).
    pub input: String,
    /// Its value (in JSON a number, or `"NaN"` / `"inf"` / `"-inf"` if not finite).
    #[serde(with = "finite_or_text")]
    pub value: f64,
    /// The limit of that input.
    pub limit: f64,
}

impl BadCommand {
    /// What happened, for people (after "node `controller` (pid N) ").
    pub fn describe(&self) -> String {
        let what = if self.value.is_finite() {
            format!(
                "sent a command outside the envelope: {} = {}, limit |{}| ≤ {} (amsim run \
                 --max-thrust / --max-torque; --bad-command clamp clamps instead)",
                self.input, self.value, self.input, self.limit
            )
        } else {
            format!(
                "sent a non-finite command that its control law did not compute: {} = {} \
                 (damaged or forged on the way)",
                self.input,
                if self.value.is_nan() {
                    "NaN".to_string()
                } else {
                    self.value.to_string()
                }
            )
        };
        format!("{what}; refused by the plant at t = {} s", self.t)
    }
}

/// A value that may be non-finite, in JSON: the number, or its text (`"NaN"`, `"inf"`).
mod finite_or_text {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            v.serialize(s)
        } else {
            v.to_string().serialize(s)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum V {
            N(f64),
            T(String),
        }
        Ok(match V::deserialize(d)? {
            V::N(v) => v,
            V::T(t) => t.parse().unwrap_or(f64::NAN),
        })
    }
}

/// What the plant reports at the end of a run (`plant-report.json`, merged into `run.json`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlantReport {
    /// Rows a complete run logs (N + 1).
    pub samples_planned: u64,
    /// Rows logged.
    pub rows_logged: u64,
    /// Whether every planned sample was logged.
    pub completed: bool,
    /// The divergence that ended the run, if any.
    pub divergence: Option<String>,
    /// The failure that ended the run, if any.
    pub failure: Option<String>,
    /// Realtime: samples whose command missed its deadline (the last command was held).
    pub deadline_misses: u64,
    /// Realtime: the first missed sample indices.
    pub missed_samples: Vec<u64>,
    /// Realtime: commands that arrived after their deadline (discarded).
    pub late_commands: u64,
    /// Lockstep: telemetry rows dropped for a tap that stalled longer than
    /// [`crate::services::TAP_STALL`] (realtime taps may lose rows without a count).
    #[serde(default)]
    pub telemetry_dropped: u64,
    /// The command that ended the run (policy `stop`, or a non-finite one), if any.
    #[serde(default)]
    pub bad_command: Option<BadCommand>,
    /// Policy `clamp`: commands outside the envelope that were clamped and applied.
    #[serde(default)]
    pub commands_clamped: u64,
    /// Policy `clamp`: the first sample whose command was clamped.
    #[serde(default)]
    pub first_clamped_sample: Option<u64>,
    /// Wall time from the first to the last sample, s.
    pub loop_seconds: f64,
    /// Samples per second of wall time.
    pub samples_per_second: f64,
    /// Latency distributions.
    pub latency: Latencies,
}

/// The plant's latency histograms, one per span of the chain (summarised into [`Latencies`]).
#[derive(Default)]
pub(super) struct Hists {
    s2a: Latency,
    p2o: Latency,
    obs: Latency,
    o2c: Latency,
    ctl: Latency,
    c2p: Latency,
    pub(super) jitter: Latency,
}

impl Hists {
    #[inline]
    pub(super) fn record(&mut self, c: &CommandMsg, recv: u64) {
        let [meas_sent, obs_recv, est_sent] = c.chain_ns;
        self.s2a.record_span(meas_sent, recv);
        self.p2o.record_span(meas_sent, obs_recv);
        self.obs.record_span(obs_recv, est_sent);
        self.o2c.record_span(est_sent, c.ctl_recv_ns);
        self.ctl.record_span(c.ctl_recv_ns, c.sent_ns);
        self.c2p.record_span(c.sent_ns, recv);
    }

    /// Count, p50, p99, p99.9 and max of the sensor → actuator latency so far, ns.
    pub(super) fn sensor_to_actuator_ns(&self) -> [u64; 5] {
        self.s2a.quantiles_ns()
    }

    pub(super) fn summary(&self) -> Latencies {
        Latencies {
            sensor_to_actuator: self.s2a.summary(),
            plant_to_observer: self.p2o.summary(),
            observer_compute: self.obs.summary(),
            observer_to_controller: self.o2c.summary(),
            controller_compute: self.ctl.summary(),
            controller_to_plant: self.c2p.summary(),
            release_jitter: self.jitter.summary(),
        }
    }
}
