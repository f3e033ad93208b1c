//! A control law is named only in the files it owns, so a sixth law touches at most four product
//! files: its module `controller/src/law/<name>.rs` (brackets, gains and their parameter table),
//! the table entry in `controller/src/law/table.rs`, and its section in the embedded
//! scenario files `controller/scenarios/*.toml` (docs/architecture.md, "How to add a control
//! law"). Everything else (enum, CLI values, FMU parameters and texts, plot colours, scenario
//! sections) derives from the table.
//!
//! The test scans the product sources for every law's name and label as a word of the code (in
//! identifiers split at `_` and at lower-to-upper case changes, and in string literals), with
//! comments removed. A law may also be named by another law's module (GFTSM and CNSM build on the
//! CNGFTSM brackets and gains); there is no other exception.

use amsim_controller::ControllerKind;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The product source trees (relative to the workspace root).
const PRODUCT_DIRS: &[&str] = &[
    "controller/src",
    "plant/src",
    "src",
    "fmu/fmi2/src",
    "fmu/models/src",
    "fmu/export",
    "ipc/src",
    "ipcbench/src",
    "xtask/src",
];

/// The one file every law is registered in (the law table).
const REGISTRY: &str = "controller/src/law/table.rs";

/// Frozen records that name laws on purpose: the parameter order of the controller FMU's v1
/// state blob, which must never change (old blobs are upgraded from it).
const FROZEN: &[&str] = &["fmu/models/src/controller/legacy.rs"];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("controller/ lives in the workspace")
        .to_path_buf()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.map(|e| e.expect("readable directory entry")) {
        let path = e.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The source with every comment replaced by a space (string and character literals kept,
/// lifetimes told apart from character literals).
fn strip_comments(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    while i < c.len() {
        let ch = c[i];
        if ch == '/' && at(i + 1) == '/' {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            out.push(' ');
        } else if ch == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if (ch == 'r' || (ch == 'b' && at(i + 1) == 'r'))
            && !at(i.wrapping_sub(1)).is_alphanumeric()
            && {
                let s = if ch == 'b' { i + 2 } else { i + 1 };
                let mut j = s;
                while at(j) == '#' {
                    j += 1;
                }
                at(j) == '"'
            }
        {
            // Raw string r#"…"#: copy up to the matching quote and hashes.
            let mut j = if ch == 'b' { i + 2 } else { i + 1 };
            let mut hashes = 0;
            while at(j) == '#' {
                hashes += 1;
                j += 1;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (1..=hashes).all(|h| at(j + h) == '#') {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.extend(&c[i..j.min(c.len())]);
            i = j;
        } else if ch == '"' {
            let mut j = i + 1;
            while j < c.len() && c[j] != '"' {
                if c[j] == '\\' {
                    j += 1;
                }
                j += 1;
            }
            out.extend(&c[i..(j + 1).min(c.len())]);
            i = j + 1;
        } else if ch == '\'' {
            // 'x', '\n', '\u{…}' are literals; 'a (no closing quote right after) a lifetime.
            let end = if at(i + 1) == '\\' {
                (i + 2..c.len()).find(|&j| c[j] == '\'')
            } else if at(i + 2) == '\'' {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    out.extend(&c[i..=e]);
                    i = e + 1;
                }
                None => {
                    out.push(ch);
                    i += 1;
                }
            }
        } else {
            out.push(ch);
            i += 1;
        }
    }
    out
}

/// The lower-cased words of `code`: alphanumeric runs, split at `_` and where a lower-case
/// letter or digit is followed by an upper-case one (`CnsmGains` → `cnsm`, `gains`).
fn words(code: &str) -> BTreeSet<String> {
    let mut set = BTreeSet::new();
    for token in code.split(|ch: char| !ch.is_alphanumeric()) {
        let mut word = String::new();
        let mut prev_lower = false;
        for ch in token.chars() {
            if ch.is_uppercase() && prev_lower && !word.is_empty() {
                set.insert(std::mem::take(&mut word));
            }
            prev_lower = ch.is_lowercase() || ch.is_ascii_digit();
            word.extend(ch.to_lowercase());
        }
        if !word.is_empty() {
            set.insert(word);
        }
    }
    set
}

/// Every product file (relative path) whose code names `kind`.
fn files_naming(kind: ControllerKind, sources: &[(String, BTreeSet<String>)]) -> Vec<String> {
    let name = kind.name().to_lowercase();
    let label = kind.label().to_lowercase();
    sources
        .iter()
        .filter(|(_, w)| w.contains(&name) || w.contains(&label))
        .map(|(f, _)| f.clone())
        .collect()
}

fn product_sources() -> Vec<(String, BTreeSet<String>)> {
    let root = workspace_root();
    let mut files = Vec::new();
    for dir in PRODUCT_DIRS {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "found only {} product files", files.len());
    files
        .into_iter()
        .map(|f| {
            let rel = f
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let text = std::fs::read_to_string(&f).unwrap();
            // A file's unit tests may name laws in their test data: only its product code counts.
            let code = match text.find("#[cfg(test)]\nmod tests") {
                Some(i) => &text[..i],
                None => &text,
            };
            (rel, words(&strip_comments(code)))
        })
        .collect()
}

fn module_of(kind: ControllerKind) -> String {
    format!("controller/src/law/{}.rs", kind.name())
}

#[test]
fn each_law_is_named_only_in_the_files_it_owns() {
    let sources = product_sources();
    let law_modules: Vec<String> = ControllerKind::ALL.into_iter().map(module_of).collect();
    let mut report = String::new();
    for kind in ControllerKind::ALL {
        let files = files_naming(kind, &sources);
        assert!(
            files.contains(&module_of(kind)),
            "{kind}: its module {} does not name it: {files:?}",
            module_of(kind)
        );
        assert!(
            files.iter().any(|f| f == REGISTRY),
            "{kind}: not registered"
        );
        let stray: Vec<&String> = files
            .iter()
            .filter(|f| *f != REGISTRY && !law_modules.contains(f) && !FROZEN.contains(&f.as_str()))
            .collect();
        assert!(
            stray.is_empty(),
            "{kind} is named outside the files a law owns (derive it from the law table): {stray:?}"
        );
        let outside: Vec<&String> = files.iter().filter(|f| **f != module_of(kind)).collect();
        report.push_str(&format!(
            "{:8} named in {} product files outside its module: {outside:?}\n",
            kind.name(),
            outside.len()
        ));
    }
    println!("{report}");
}

/// The scanner itself: it finds names in code and strings, not in comments, and splits
/// compound identifiers.
#[test]
fn the_scanner_sees_code_and_strings_but_not_comments() {
    let src = r##"
        // cnsm in a line comment
        /* ibc in a /* nested */ block comment */
        /// doc: cpid
        fn f<'a>(x: &'a str) -> char { let _ = "a \"gftsm\" string"; let _ = r#"raw "cngftsm""#; 'x' }
        struct CngftsmGains; const IBC_GAIN: u8 = b'\'';
        let the_cpid_law = 1;
    "##;
    let w = words(&strip_comments(src));
    for present in [
        "gftsm", "cngftsm", "gains", "ibc", "cpid", "the", "law", "a", "x",
    ] {
        assert!(w.contains(present), "{present} missing from {w:?}");
    }
    let w = words(&strip_comments("// cnsm\n/* ibc */\n/// cpid\nfn g() {}\n"));
    for absent in ["cnsm", "ibc", "cpid", "doc"] {
        assert!(!w.contains(absent), "{absent} seen in {w:?}");
    }
    assert!(words("libc SomeIbcThing").contains("ibc"));
    assert!(!words("libc").contains("ibc"));
}
