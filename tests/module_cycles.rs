//! No module cycles: within each listed crate, no module depends on itself through other
//! modules (`crate::a` uses `crate::b`, which uses `crate::a`, directly or through others).
//!
//! A dependency is any path in the code (not in comments or `#[cfg(test)] mod tests`) that
//! names another module of the crate: `crate::…`, `super::…`, `self::…` or a child module
//! by its bare name (`plant::run`), also inside `use` groups (`use crate::{a, b::{c, d}}`).
//! A path resolves to the deepest module it names (`crate::node::Context` is `node`, even if
//! `Context` is re-exported from `node::context`), so a child that reaches its parent's
//! re-exports depends on its parent.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// The crates checked (source directories relative to the workspace root), each with the
/// fewest modules and dependencies the checker must find in it (so that a checker that stopped
/// seeing a crate's modules fails instead of finding no cycle in nothing).
const CRATES: &[(&str, usize, usize)] = &[
    ("ipc/src", 30, 120),
    ("ipcbench/src", 15, 50),
    ("src", 30, 60),
    ("plant/src", 12, 30),
    ("fmu/fmi2/src", 20, 60),
    ("fmu/models/src", 25, 50),
    ("fmu/import/src", 8, 15),
    ("fmu/cosim/src", 4, 4),
    ("controller/src", 20, 40),
    ("xtask/src", 6, 6),
];

type Module = Vec<String>;

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

/// Every module file under `src` (the crate root is `lib.rs`, or `main.rs` without one;
/// `src/bin`, and `main.rs` beside a `lib.rs`, are other crates).
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    fn walk(dir: &Path, prefix: &[String], lib: bool, out: &mut BTreeMap<Module, PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            let file = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                if prefix.is_empty() && file == "bin" {
                    continue;
                }
                let mut sub = prefix.to_vec();
                sub.push(file);
                walk(&p, &sub, lib, out);
            } else if let Some(stem) = file.strip_suffix(".rs") {
                let m = match stem {
                    "lib" | "mod" => prefix.to_vec(),
                    "main" if prefix.is_empty() && lib => continue,
                    "main" if prefix.is_empty() => Vec::new(),
                    s => [prefix, &[s.to_string()]].concat(),
                };
                out.insert(m, p);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], src.join("lib.rs").exists(), &mut out);
    out
}

/// The code of a file without comments and without its trailing `#[cfg(test)]` module.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Parse the path segments starting at `s` (after a leading `x::`): `a::b::C`, with `{…}`
/// groups expanded. Returns each full path (without the leading segment).
fn paths(s: &str) -> Vec<Module> {
    fn parse(s: &mut std::iter::Peekable<std::str::Chars>, prefix: Module, out: &mut Vec<Module>) {
        let mut path = prefix;
        loop {
            while s.peek().is_some_and(|c| c.is_whitespace()) {
                s.next();
            }
            if s.peek() == Some(&'{') {
                s.next();
                loop {
                    parse(s, path.clone(), out);
                    while s.peek().is_some_and(|c| c.is_whitespace()) {
                        s.next();
                    }
                    match s.next() {
                        Some(',') => continue,
                        _ => return, // `}` (or the end)
                    }
                }
            }
            let mut seg = String::new();
            while let Some(&c) = s.peek() {
                if !is_ident(c) {
                    break;
                }
                seg.push(c);
                s.next();
            }
            if seg.is_empty() {
                out.push(path);
                return;
            }
            path.push(seg);
            let rest: String = s.clone().take(2).collect();
            if rest == "::" {
                s.next();
                s.next();
            } else {
                out.push(path);
                return;
            }
        }
    }
    let mut out = Vec::new();
    parse(&mut s.chars().peekable(), Vec::new(), &mut out);
    out
}

/// The modules that `module` (whose code is `code`) depends on.
fn dependencies(module: &Module, code: &str, all: &BTreeSet<Module>) -> BTreeSet<Module> {
    let children: BTreeSet<&str> = all
        .iter()
        .filter(|m| m.len() == module.len() + 1 && m.starts_with(module))
        .map(|m| m[module.len()].as_str())
        .collect();
    let mut deps = BTreeSet::new();
    let chars: Vec<(usize, char)> = code.char_indices().collect();
    for (n, &(i, c)) in chars.iter().enumerate() {
        let starts_word = n == 0 || {
            let p = chars[n - 1].1;
            !is_ident(p) && p != ':' && p != '.'
        };
        if !is_ident(c) || !starts_word {
            continue;
        }
        let word: String = code[i..].chars().take_while(|&c| is_ident(c)).collect();
        let after = &code[i + word.len()..];
        let Some(rest) = after.strip_prefix("::") else {
            continue;
        };
        // Where the path starts, and the segments after its first one.
        let (base, rest) = match word.as_str() {
            "crate" => (Vec::new(), rest),
            "self" => (module.clone(), rest),
            "super" => {
                let mut base = module.clone();
                base.pop();
                let mut rest = rest;
                while let Some(r) = rest.strip_prefix("super::") {
                    base.pop();
                    rest = r;
                }
                (base, rest)
            }
            w if children.contains(w) => ([module.clone(), vec![w.to_string()]].concat(), rest),
            _ => continue,
        };
        for path in paths(rest) {
            let mut target = base.clone();
            for seg in path {
                let mut deeper = target.clone();
                deeper.push(seg);
                if all.contains(&deeper) {
                    target = deeper;
                } else {
                    break;
                }
            }
            if &target != module {
                deps.insert(target);
            }
        }
    }
    deps
}

/// The dependency graph of the crate at `src`.
fn graph(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let files = modules(src);
    let all: BTreeSet<Module> = files.keys().cloned().collect();
    files
        .iter()
        .map(|(m, path)| {
            let text = std::fs::read_to_string(path).unwrap();
            (m.clone(), dependencies(m, &code(&text), &all))
        })
        .collect()
}

/// One cycle per edge that closes one, as `a -> b -> a`.
fn cycles(g: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<String> {
    let mut found = Vec::new();
    for (a, deps) in g {
        for b in deps {
            // Shortest way back from b to a.
            let mut prev: BTreeMap<&Module, &Module> = BTreeMap::new();
            let mut queue = VecDeque::from([b]);
            let mut seen = BTreeSet::from([b]);
            while let Some(m) = queue.pop_front() {
                if m == a {
                    let mut chain = vec![name(a)];
                    let mut at = a;
                    while at != b {
                        at = prev[at];
                        chain.push(name(at));
                    }
                    chain.push(name(a));
                    chain.reverse();
                    found.push(chain.join(" -> "));
                    break;
                }
                for n in g.get(m).into_iter().flatten() {
                    if seen.insert(n) {
                        prev.insert(n, m);
                        queue.push_back(n);
                    }
                }
            }
        }
    }
    found
}

#[test]
fn the_listed_crates_have_no_module_cycles() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for &(src, modules, dependencies) in CRATES {
        let g = graph(&root.join(src));
        let edges: usize = g.values().map(BTreeSet::len).sum();
        assert!(
            g.len() >= modules && edges >= dependencies,
            "{src}: {} modules, {edges} dependencies: fewer than the {modules} and \
             {dependencies} expected",
            g.len()
        );
        let found = cycles(&g);
        assert!(
            found.is_empty(),
            "{src} has module cycles:\n{}",
            found.join("\n")
        );
        eprintln!(
            "{src}: {} modules, {edges} dependencies, no cycles",
            g.len()
        );
    }
}

#[test]
fn the_checker_sees_through_groups_relative_paths_and_re_exports() {
    let dir = std::env::temp_dir().join(format!("amsim-module-cycles-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("node")).unwrap();
    let write = |p: &str, t: &str| std::fs::write(dir.join(p), t).unwrap();
    write("lib.rs", "pub mod a;\npub mod b;\npub mod node;\n");
    // a -> b through a nested use group; b -> a through a path expression.
    write("a.rs", "use crate::{x, b::{Thing, other}};\n");
    write(
        "b.rs",
        "// crate::c in a comment is no dependency\npub fn f() { crate::a::g() }\n",
    );
    // node -> node::plant by the child's bare name; node::plant -> node by a re-export.
    write(
        "node/mod.rs",
        "pub mod plant;\npub use plant::Plant;\nfn r() { plant::run() }\n",
    );
    write(
        "node/plant.rs",
        "use super::Context;\n#[cfg(test)]\nmod tests { use crate::a; }\n",
    );
    let g = graph(&dir);
    let m = |s: &str| -> Module { s.split("::").map(str::to_string).collect() };
    assert_eq!(g[&m("a")], BTreeSet::from([Vec::new(), m("b")]));
    assert_eq!(g[&m("b")], BTreeSet::from([m("a")]));
    assert_eq!(g[&m("node::plant")], BTreeSet::from([m("node")]));
    let found = cycles(&g);
    assert!(found.contains(&"a -> b -> a".to_string()), "{found:?}");
    assert!(
        found.contains(&"node -> node::plant -> node".to_string()),
        "{found:?}"
    );
    // Without the back edges there is no cycle.
    write("b.rs", "pub fn f() {}\n");
    write("node/plant.rs", "use super::context::Context;\n");
    write("node/context.rs", "pub struct Context;\n");
    assert_eq!(cycles(&graph(&dir)), Vec::<String>::new());
    std::fs::remove_dir_all(dir).unwrap();
}
