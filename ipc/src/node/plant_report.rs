//! What the plant node reports at the end of a run (`plant-report.json`, merged into
//! `run.json` by the orchestrator), and the latency histograms it fills.

use crate::payload::CommandMsg;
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
