//! An FMU model is one folder and one list entry: everything that is the model's own lives in
//! `fmu/models/src/<folder>/` (its `ScenarioModel` implementation on the generic adapter, its
//! variable table, step, outputs, state and legacy upgrades, GUIDs, documentation intro and
//! icon), and outside it the model is named only by its entry in the crate root's `models!`
//! list (`fmu/models/src/lib.rs`, which also re-exports the instance type) and by its two-file
//! export crate `fmu/export/<folder>/` (`Cargo.toml`, and `src/lib.rs` with one
//! `export_fmi2!`: a cdylib exports one model's `fmi2*` symbols, so each model has its own).
//! docs/architecture.md, "How to add an FMU model".
//!
//! The one exception is `fmu/models/src/golden.rs`, the golden FMU states of the paper's
//! controller–plant pair, which runs the two together and so names both.
//!
//! The test scans the product sources of the FMU side (`fmu/models/src`, `fmu/export`,
//! `xtask/src`; comments and `#[cfg(test)]` modules removed) for each model's module path
//! (`<folder>::`) and its types (`<Folder>`, `<Folder>Fmu`) as words of the code.

use amsim_fmu_models::MODELS;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The FMU side's product source trees (relative to the workspace root).
const PRODUCT_DIRS: &[&str] = &["fmu/models/src", "fmu/export", "xtask/src"];

/// The list of models (and the re-export of their instance types).
const LIST: &str = "fmu/models/src/lib.rs";

/// The paper pair's golden states (names both models, see the module docs).
const PAIR: &str = "fmu/models/src/golden.rs";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()) {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root())
        .unwrap()
        .to_string_lossy()
        .replace('\\', "/")
}

/// The code of a file without `//` comments and without its `#[cfg(test)]` module.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or_default();
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Whether `code` has `word` as a whole word (followed by `follow` if given).
fn names(code: &str, word: &str, follow: &str) -> bool {
    code.match_indices(word).any(|(i, _)| {
        let before = code[..i].chars().next_back();
        let after = &code[i + word.len()..];
        !before.is_some_and(is_ident)
            && !after.chars().next().is_some_and(is_ident)
            && after.starts_with(follow)
    })
}

fn camel(folder: &str) -> String {
    folder
        .split('_')
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect::<String>())
                .unwrap_or_default()
        })
        .collect()
}

#[test]
fn a_model_is_its_folder_its_list_entry_and_its_export_crate() {
    let root = root();
    let mut product = Vec::new();
    for d in PRODUCT_DIRS {
        files(&root.join(d), &mut product);
    }
    product.retain(|p| p.extension().is_some_and(|x| x == "rs"));
    product.sort();
    let list = std::fs::read_to_string(root.join(LIST)).unwrap();
    for m in MODELS {
        let folder = root.join("fmu/models/src").join(m.folder);
        let mut own = Vec::new();
        files(&folder, &mut own);
        let own: BTreeSet<String> = own
            .iter()
            .map(|p| rel(p).trim_start_matches("fmu/models/src/").to_string())
            .collect();
        for f in ["mod.rs", "variables.rs", "intro.rs", "icon.png"] {
            assert!(
                own.contains(&format!("{}/{f}", m.folder)),
                "{}: no {f} in its folder ({own:?})",
                m.folder
            );
        }
        // The model's entry is in the one list.
        let entry = format!("{}::{}Fmu", m.folder, camel(m.folder));
        assert!(
            list.contains(&entry),
            "{LIST} does not list {entry} in `models!`"
        );
        // The export crate: two files.
        let export = root.join("fmu/export").join(m.folder);
        let mut crate_files = Vec::new();
        files(&export, &mut crate_files);
        let crate_files: BTreeSet<String> = crate_files
            .iter()
            .map(|p| rel(p))
            .filter(|p| !p.ends_with("Cargo.lock"))
            .collect();
        let dir = format!("fmu/export/{}", m.folder);
        assert_eq!(
            crate_files,
            BTreeSet::from([format!("{dir}/Cargo.toml"), format!("{dir}/src/lib.rs")]),
            "{}: the export crate is more than its two files",
            m.folder
        );
        // Outside its folder, only the list, its export crate and the pair's goldens name it.
        let ty = camel(m.folder);
        let fmu_ty = format!("{ty}Fmu");
        let naming: BTreeSet<String> = product
            .iter()
            .filter(|p| !p.starts_with(&folder))
            .filter(|p| {
                let c = code(&std::fs::read_to_string(p).unwrap());
                names(&c, m.folder, "::") || names(&c, &ty, "") || names(&c, &fmu_ty, "")
            })
            .map(|p| rel(p))
            .collect();
        let allowed = BTreeSet::from([
            LIST.to_string(),
            PAIR.to_string(),
            format!("{dir}/src/lib.rs"),
        ]);
        let extra: Vec<&String> = naming.difference(&allowed).collect();
        assert!(
            extra.is_empty(),
            "{}: named outside its folder, list and export crate by {extra:?}",
            m.folder
        );
        eprintln!(
            "{}: {} files in fmu/models/src/{}/ ({}); named outside it by {:?}",
            m.folder,
            own.len(),
            m.folder,
            own.iter()
                .map(|f| f.trim_start_matches(&format!("{}/", m.folder)))
                .collect::<Vec<_>>()
                .join(", "),
            naming
        );
    }
}

#[test]
fn the_scanner_sees_paths_and_type_names_as_words() {
    let c =
        code("use crate::plant::PlantFmu; // controller::X\nfn f() { amsim_controller::x() }\n");
    assert!(names(&c, "plant", "::"));
    assert!(names(&c, "PlantFmu", ""));
    assert!(
        !names(&c, "controller", "::"),
        "a comment and a longer word are not names"
    );
    assert!(!names(&c, "Plant", ""), "PlantFmu is not Plant");
    assert_eq!(camel("robot_arm"), "RobotArm");
}
