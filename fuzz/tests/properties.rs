//! Generated inputs for the harnesses (proptest): scenario files made by mutating the embedded
//! scenarios line by line (values replaced by edge values, lines deleted, duplicated, cut,
//! unknown keys added), raw bytes, and FMI call sequences. The case count is the proptest
//! default (256 per property; `PROPTEST_CASES` raises it for a longer campaign) and the seed
//! is fixed unless `PROPTEST_RNG_SEED` is set.

use amsim_controller::scenario::embedded;
use amsim_fuzz::{fmi_calls, scenario};
use proptest::prelude::*;

/// Values a mutated line may get.
const VALUES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "1e-308",
    "1e305",
    "2e9",
    "\"x\"",
    "[]",
    "{}",
    "true",
    "3",
    "[nan]",
    "[1.0, -1.0]",
    "{ kind = \"none\", value = 3 }",
    "{ kind = \"step\", t = nan, value = 1 }",
    "1e5",
    "1e-9",
    "99999999999999999999",
];

#[derive(Debug, Clone)]
enum Edit {
    Replace(usize, usize),
    Delete(usize),
    Duplicate(usize),
    Cut(usize),
    Unknown(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 0..VALUES.len()).prop_map(|(l, v)| Edit::Replace(l, v)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Duplicate),
        any::<usize>().prop_map(Edit::Cut),
        any::<usize>().prop_map(Edit::Unknown),
    ]
}

fn mutate(base: &str, edits: &[Edit]) -> String {
    let mut lines: Vec<String> = base.lines().map(str::to_string).collect();
    for e in edits {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match *e {
            Edit::Replace(l, v) => {
                let line = &mut lines[l % n];
                if let Some(eq) = line.find('=') {
                    *line = format!("{}= {}", &line[..eq], VALUES[v]);
                }
            }
            Edit::Delete(l) => {
                lines.remove(l % n);
            }
            Edit::Duplicate(l) => {
                let line = lines[l % n].clone();
                lines.insert(l % n, line);
            }
            Edit::Cut(l) => {
                let line = &mut lines[l % n];
                let at = l % (line.len() + 1);
                let at = (0..=at)
                    .rev()
                    .find(|&i| line.is_char_boundary(i))
                    .unwrap_or(0);
                line.truncate(at);
            }
            Edit::Unknown(l) => lines.insert(l % n, "no_such_key = 1".to_string()),
        }
    }
    lines.join("\n")
}

/// The test command's cases are the same on every run (seed 0x5eed, so that a new failure is
/// a change of the code, not of luck); `PROPTEST_RNG_SEED=N` picks other cases for a campaign.
fn config() -> ProptestConfig {
    let base = ProptestConfig::default();
    if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
        base
    } else {
        ProptestConfig {
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
            ..base
        }
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_scenarios(which in 0..2usize, edits in prop::collection::vec(edit(), 1..4)) {
        let base = embedded(["paper", "wall"][which]).expect("embedded scenario");
        let text = mutate(base, &edits);
        scenario::check(text.as_bytes());
    }

    #[test]
    fn raw_bytes_as_scenarios(data in prop::collection::vec(any::<u8>(), 0..512)) {
        scenario::check(&data);
    }

    #[test]
    fn fmi_call_sequences(data in prop::collection::vec(any::<u8>(), 1..160)) {
        fmi_calls::check(&data);
    }

    #[test]
    fn fmi_call_sequences_that_initialize(model in 0..2u8,
                                          tail in prop::collection::vec(any::<u8>(), 0..120)) {
        // setupExperiment, enter, exit first, so that most of the budget is spent in
        // stepComplete and the states after it.
        let mut data = vec![model, 0, 0, 0, 0, 1, 2];
        data.extend(tail);
        fmi_calls::check(&data);
    }
}
