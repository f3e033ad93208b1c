//! Judging a node's exit: whether it ends the run, and who is to blame. A killed or crashed
//! node is itself the culprit; for a watchdog exit (a symptom), it is the first node of the
//! chain plant → observer → controller that is behind its upstream according to the status
//! blackboards.

use super::children::describe;
use super::report::NodeFailure;
use crate::node::{protocol_culprit, PlantReport, EXIT_WATCHDOG};
use crate::payload::StatusMsg;
use crate::role::Role;
use std::process::ExitStatus;

/// Where the run is, for judging an exit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Spawned, handshake under way.
    Starting,
    /// Go given, loop running.
    Running,
    /// Told to stop: every exit is expected.
    Stopping,
}

/// The sample a node was at, from its progress (plant: the sample whose measurement it
/// published last; observer / controller: the first sample they did not answer).
pub fn at_sample(role: Role, s: &StatusMsg) -> u64 {
    match role {
        Role::Plant => s.done.saturating_sub(1),
        _ => s.done,
    }
}

/// After a watchdog fired: the first node of the chain that is behind its upstream, from the
/// progress (`done`) of plant, observer and controller.
pub fn stalled([p, o, c]: [u64; 3]) -> Role {
    if o < p {
        Role::Observer
    } else if c < o {
        Role::Controller
    } else {
        Role::Plant
    }
}

/// The failure that `role`'s exit with `status` at `stage` means, if it means one (`None`: an
/// expected exit). `statuses` are the status blackboards in [`Role::ALL`] order, `pid` gives
/// a role's process id.
pub fn judge(
    role: Role,
    status: &ExitStatus,
    stage: Stage,
    statuses: &[StatusMsg; 3],
    pid: impl Fn(Role) -> u32,
    watchdog_ms: u64,
) -> Option<NodeFailure> {
    let expected = stage == Stage::Stopping || (role == Role::Plant && status.success());
    if expected {
        return None;
    }
    let watchdog = status.code() == Some(i32::from(EXIT_WATCHDOG));
    if let Some(sender) = status.code().and_then(protocol_culprit) {
        // The node rejected a message: its sender broke the protocol.
        return Some(NodeFailure {
            node: sender,
            pid: pid(sender),
            at_sample: at_sample(sender, &statuses[sender.index()]),
            cause: format!(
                "sent a message that the {role} rejected (wrong layout version or sample index)"
            ),
        });
    }
    let culprit = if watchdog {
        stalled(statuses.map(|s| s.done))
    } else {
        role
    };
    let cause = if watchdog && culprit != role {
        format!("stopped answering ({role}'s watchdog fired after {watchdog_ms} ms)")
    } else if watchdog {
        // It timed out waiting for its upstream, yet is itself behind: the whole loop
        // stalled (on this VM: the machine was starved for longer than the watchdog).
        format!("stalled with the whole loop for over {watchdog_ms} ms (machine overloaded?)")
    } else if stage == Stage::Starting {
        format!("{} during start-up", describe(status))
    } else {
        describe(status)
    };
    Some(NodeFailure {
        node: culprit,
        pid: pid(culprit),
        at_sample: at_sample(culprit, &statuses[culprit.index()]),
        cause,
    })
}

/// A plant that exited normally but early without diverging either refused a command
/// outside the envelope — a failure of the node that sent it, the controller — or was told to
/// stop by someone else (e.g. SIGTERM sent to it directly): a failure of the plant. `pid`
/// gives a role's process id.
pub fn plant_ended_early(report: &PlantReport, pid: impl Fn(Role) -> u32) -> Option<NodeFailure> {
    if let Some(bad) = &report.bad_command {
        return Some(NodeFailure {
            node: bad.from,
            pid: pid(bad.from),
            at_sample: bad.sample,
            cause: bad.describe(),
        });
    }
    (!report.completed && report.divergence.is_none()).then(|| NodeFailure {
        node: Role::Plant,
        pid: pid(Role::Plant),
        at_sample: report.rows_logged,
        cause: report
            .failure
            .clone()
            .unwrap_or_else(|| "ended early".into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::protocol_exit;
    use std::os::unix::process::ExitStatusExt;

    fn progress(done: [u64; 3]) -> [StatusMsg; 3] {
        done.map(|done| StatusMsg {
            done,
            ..StatusMsg::default()
        })
    }

    fn exited(code: i32) -> ExitStatus {
        ExitStatus::from_raw(code << 8)
    }

    fn pid(r: Role) -> u32 {
        100 + r.index() as u32
    }

    #[test]
    fn a_watchdog_exit_blames_the_first_node_behind_its_upstream() {
        let wd = exited(i32::from(EXIT_WATCHDOG));
        // The plant published 10, the observer answered 9: the observer stopped answering.
        let s = progress([10, 9, 9]);
        let f = judge(Role::Plant, &wd, Stage::Running, &s, pid, 1000).unwrap();
        assert_eq!((f.node, f.pid, f.at_sample), (Role::Observer, 101, 9));
        assert!(f.cause.contains("plant's watchdog"), "{f}");
        // Observer up to date, controller behind.
        let f = judge(
            Role::Plant,
            &wd,
            Stage::Running,
            &progress([10, 10, 9]),
            pid,
            1000,
        );
        assert_eq!(f.unwrap().node, Role::Controller);
        // Everyone caught up, yet the observer's watchdog fired: the plant went silent.
        let f = judge(
            Role::Observer,
            &wd,
            Stage::Running,
            &progress([10, 10, 10]),
            pid,
            1000,
        );
        let f = f.unwrap();
        assert_eq!((f.node, f.at_sample), (Role::Plant, 9));
        // The plant itself timed out while caught up: the whole loop stalled.
        let f = judge(
            Role::Plant,
            &wd,
            Stage::Running,
            &progress([10, 10, 10]),
            pid,
            1000,
        );
        assert!(f.unwrap().cause.contains("stalled"));
    }

    #[test]
    fn a_protocol_exit_blames_the_sender() {
        let s = progress([10, 10, 9]);
        let st = exited(i32::from(protocol_exit(Role::Controller)));
        let f = judge(Role::Plant, &st, Stage::Running, &s, pid, 1000).unwrap();
        assert_eq!((f.node, f.pid, f.at_sample), (Role::Controller, 102, 9));
        assert!(f.cause.contains("plant rejected"), "{f}");
        let st = exited(i32::from(protocol_exit(Role::Plant)));
        let f = judge(Role::Observer, &st, Stage::Running, &s, pid, 1000).unwrap();
        assert_eq!(f.node, Role::Plant);
    }

    #[test]
    fn kills_blame_the_killed_node_and_expected_exits_blame_nobody() {
        let killed = ExitStatus::from_raw(libc::SIGKILL);
        let s = progress([10, 10, 10]);
        let f = judge(Role::Controller, &killed, Stage::Running, &s, pid, 1000).unwrap();
        assert_eq!(f.node, Role::Controller);
        assert!(f.to_string().contains("SIGKILL"), "{f}");
        let f = judge(Role::Observer, &exited(1), Stage::Starting, &s, pid, 1000).unwrap();
        assert!(f.cause.ends_with("during start-up"), "{f}");
        assert!(judge(Role::Plant, &exited(0), Stage::Running, &s, pid, 1000).is_none());
        assert!(judge(Role::Observer, &killed, Stage::Stopping, &s, pid, 1000).is_none());
        // An observer that exits "normally" mid-run is not expected.
        assert!(judge(Role::Observer, &exited(0), Stage::Running, &s, pid, 1000).is_some());
    }

    #[test]
    fn a_refused_command_is_the_failure_of_the_node_that_sent_it() {
        let p = PlantReport {
            samples_planned: 100,
            rows_logged: 40,
            bad_command: Some(crate::node::BadCommand {
                from: Role::Controller,
                sample: 40,
                t: 0.04,
                input: "U1".into(),
                value: f64::NAN,
                limit: 882.0,
            }),
            ..PlantReport::default()
        };
        let f = plant_ended_early(&p, pid).expect("a failure");
        assert_eq!((f.node, f.pid, f.at_sample), (Role::Controller, 102, 40));
        let msg = f.to_string();
        assert!(msg.contains("node `controller` (pid 102)"), "{msg}");
        assert!(
            msg.contains("U1 = NaN") && msg.contains("sample 40"),
            "{msg}"
        );
        assert!(!msg.contains("diverged"), "{msg}");
    }

    #[test]
    fn a_plant_that_stopped_early_without_diverging_is_a_failure() {
        let mut p = PlantReport {
            samples_planned: 100,
            rows_logged: 40,
            failure: Some("plant: stopped on request after sample 40".into()),
            ..PlantReport::default()
        };
        let f = plant_ended_early(&p, pid).expect("ended early");
        assert_eq!((f.node, f.pid, f.at_sample), (Role::Plant, 100, 40));
        assert!(f.cause.contains("stopped on request"), "{f}");
        p.divergence = Some("diverged".into());
        assert!(
            plant_ended_early(&p, pid).is_none(),
            "a divergence is not a failure"
        );
        p.divergence = None;
        p.completed = true;
        assert!(plant_ended_early(&p, pid).is_none());
    }
}
