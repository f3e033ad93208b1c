//! The case lists of `--quick` (under a minute) and of the full run (under ten minutes).
//!
//! Both cover the same dimensions; the full run has more sizes and iterations:
//!
//! 1. base: every transport, 256 B, back-to-back, unpinned;
//! 2. payload size sweep (back-to-back, the two processes pinned to different cores: unpinned,
//!    the scheduler moves them between one and two cores, which gives two latency levels that
//!    blur a size dependence; its 256 B point is the cross-core case of 3);
//! 3. CPU placement: same core and different cores (256 B, back-to-back);
//! 4. paced at 1 ms like the control loop (256 B, unpinned);
//! 5. the three-hop chain: back-to-back and paced, unpinned and on one core.

use crate::spec::{Case, Pacing, Placement, Scenario, Transport};

/// The base payload size (a little less than the chain's `CommandMsg`, 264 B).
pub const BASE_SIZE: usize = 256;

/// Sizes of the full sweep: 64 B … 4 MiB.
pub const FULL_SIZES: [usize; 9] = [
    64,
    256,
    1 << 10,
    4 << 10,
    16 << 10,
    64 << 10,
    256 << 10,
    1 << 20,
    4 << 20,
];
/// Sizes of the quick sweep.
pub const QUICK_SIZES: [usize; 4] = [64, 4 << 10, 64 << 10, 1 << 20];

/// How many iterations each kind of case gets.
#[derive(Debug, Clone, Copy)]
struct Counts {
    warmup: u64,
    base: u64,
    sweep: u64,
    big: u64,
    placement: u64,
    paced: u64,
    chain: u64,
    chain_paced: u64,
}

const QUICK: Counts = Counts {
    warmup: 200,
    base: 2_000,
    sweep: 400,
    big: 100,
    placement: 1_000,
    paced: 300,
    chain: 1_000,
    chain_paced: 300,
};

const FULL: Counts = Counts {
    warmup: 1_000,
    base: 50_000,
    sweep: 5_000,
    big: 1_000,
    placement: 20_000,
    paced: 5_000,
    chain: 20_000,
    chain_paced: 5_000,
};

/// The cases of a run, restricted to `transports` (all if empty; the chain is kept unless
/// `transports` is non-empty and lacks [`Transport::IoxEvent`]).
pub fn cases(quick: bool, transports: &[Transport]) -> Vec<Case> {
    let c = if quick { QUICK } else { FULL };
    let sizes: &[usize] = if quick { &QUICK_SIZES } else { &FULL_SIZES };
    let keep = |t: &Transport| transports.is_empty() || transports.contains(t);
    let ts: Vec<Transport> = Transport::ALL.into_iter().filter(keep).collect();
    let case = |t: Transport, size, pacing, placement, iterations| Case {
        scenario: Scenario::PingPong(t),
        size,
        pacing,
        placement,
        warmup: c.warmup.min(iterations),
        iterations,
    };
    let mut out = Vec::new();
    for &t in &ts {
        out.push(case(
            t,
            BASE_SIZE,
            Pacing::BackToBack,
            Placement::Unpinned,
            c.base,
        ));
    }
    for &t in &ts {
        for &s in sizes.iter().filter(|&&s| s != BASE_SIZE) {
            let n = if s >= 1 << 20 { c.big } else { c.sweep };
            out.push(case(t, s, Pacing::BackToBack, Placement::CrossCore, n));
        }
    }
    for &t in &ts {
        for p in [Placement::SameCore, Placement::CrossCore] {
            out.push(case(t, BASE_SIZE, Pacing::BackToBack, p, c.placement));
        }
    }
    for &t in &ts {
        out.push(case(t, BASE_SIZE, Pacing::MS, Placement::Unpinned, c.paced));
    }
    if keep(&Transport::IoxEvent) {
        let chain = |pacing, placement, iterations| Case {
            scenario: Scenario::Chain,
            size: std::mem::size_of::<amsim_ipc::payload::CommandMsg>(),
            pacing,
            placement,
            warmup: c.warmup.min(iterations),
            iterations,
        };
        out.push(chain(Pacing::BackToBack, Placement::Unpinned, c.chain));
        out.push(chain(Pacing::BackToBack, Placement::SameCore, c.chain));
        out.push(chain(Pacing::MS, Placement::Unpinned, c.chain_paced));
        if !quick {
            out.push(chain(Pacing::MS, Placement::SameCore, c.chain_paced));
        }
    }
    out
}
