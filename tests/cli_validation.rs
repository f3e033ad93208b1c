//! Validation and messages of the `amsim` binary (issue 11): unknown keys in disturbance
//! terms and bad settle bands are refused; windows a run never reached are `null` in
//! `metrics.json` and "—" in the tables; echoed values are cut; argument errors exit 2;
//! `amsim [compare options]` is `amsim compare`.

mod common;

use common::amsim;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn amsim_takes_the_options_of_compare_and_unreached_windows_are_null_and_dashes() {
    let dir = common::temp_dir("cli-validation", "bare");
    // `amsim --out DIR` is `amsim compare --out DIR`; a 5 s run never reaches the tracking
    // (10-20 s) or stable (from 20 s) stage.
    let o = amsim(&dir, &["--set", "simulation.duration=5", "--out", "o"]);
    let stdout = common::ok(&o, "amsim --out o");
    assert!(stdout.contains("outputs written to o"), "{stdout}");
    let table: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("CNGFTSM"))
        .collect();
    assert_eq!(table.len(), 2, "{stdout}");
    assert!(table.iter().all(|l| l.contains('—')), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("o/metrics.json")).unwrap())
            .unwrap();
    let m = &json["controllers"]["cngftsm"]["metrics"];
    assert!(m["rho_max"]["approach"].as_f64().is_some(), "{m}");
    for (group, key) in [
        ("rho_max", "tracking"),
        ("rho_max", "stable"),
        ("rho_max", "stable_late"),
        ("force", "max_error_stable"),
        ("figure10_y", "anti_interference"),
        ("observer", "delay_d"),
    ] {
        assert!(m[group][key].is_null(), "{group}.{key}: {}", m[group][key]);
    }
}

#[test]
fn bad_disturbance_terms_and_settle_bands_are_refused_with_their_key() {
    let dir = common::temp_dir("cli-validation", "keys");
    for (set, needles) in [
        (
            r#"disturbance.x=[{kind = "none", value = 3}]"#,
            &["disturbance.x", "value"][..],
        ),
        (
            "metrics.settle_bands=[nan]",
            &["settle_bands", "finite"][..],
        ),
        (
            "metrics.settle_bands=[0.02, -1]",
            &["settle_bands", "> 0"][..],
        ),
    ] {
        let o = amsim(&dir, &["simulate", "--set", set]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{set}: {e}");
        assert!(needles.iter().all(|n| e.contains(n)), "{set}: {e}");
    }
    // The same in a file: file, line and key.
    std::fs::write(
        dir.join("d.toml"),
        "[disturbance]\nz = [{ kind = \"none\", value = 3 }]\n",
    )
    .unwrap();
    let o = amsim(&dir, &["simulate", "--scenario", "d.toml"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("d.toml") && e.contains("line 2") && e.contains("value"),
        "{e}"
    );
}

#[test]
fn a_huge_bad_value_is_cut_in_the_message() {
    let dir = common::temp_dir("cli-validation", "echo");
    let huge = "y".repeat(100_000);
    let set = format!("plant.m={huge}");
    let o = amsim(&dir, &["simulate", "--set", &set]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{}", &e[..e.len().min(500)]);
    assert!(
        e.contains("plant.m") && e.contains("more bytes"),
        "{}",
        &e[..500]
    );
    assert!(e.len() < 2_000, "{} bytes of error output", e.len());
    // A scenario file with a huge bad line: the parser's snippet is cut too.
    std::fs::write(dir.join("h.toml"), format!("[plant]\nm = \"{huge}\"\n")).unwrap();
    let o = amsim(&dir, &["simulate", "--scenario", "h.toml"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        e.contains("h.toml") && e.contains("line 2"),
        "{}",
        &e[..500]
    );
    assert!(e.len() < 2_000, "{} bytes of error output", e.len());
    // And a huge bad argument value (clap's message).
    let o = amsim(&dir, &["simulate", "--controller", &huge]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(e.len() < 2_000, "{} bytes of error output", e.len());
}

#[test]
fn argument_errors_exit_2_as_documented() {
    let dir = common::temp_dir("cli-validation", "exit2");
    for args in [
        &["--bogus"][..],
        &["simulate", "--out"][..],
        &["nosuchcommand"][..],
    ] {
        let o = amsim(&dir, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    let o = amsim(&dir, &["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let docs =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scenarios.md")).unwrap();
    assert!(
        docs.contains("`2` bad command-line arguments"),
        "docs/scenarios.md"
    );
}
