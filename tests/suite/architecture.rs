//! The import graph of the top-level modules (issue 12): `api` and `web` are siblings that
//! never import each other nor `server`, `kinds` and `calib` are leaves, and there is no
//! cycle. An edge A → B is a `crate::B` path (also inside a grouped `use crate::{B, C}`) in
//! code under `src/A/` or in `src/A.rs`; comments and string literals do not count.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// The modules `src/lib.rs` declares (`mod x;` or `pub mod x;`).
fn top_level_modules() -> BTreeSet<String> {
    let lib = std::fs::read_to_string(Path::new(SRC).join("lib.rs")).expect("src/lib.rs");
    lib.lines()
        .filter_map(|line| {
            let line = line.trim();
            let line = line.strip_prefix("pub ").unwrap_or(line);
            line.strip_prefix("mod ")?
                .strip_suffix(';')
                .map(str::to_owned)
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("a readable source directory") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The source without its comments and string and char literals (each replaced by a space),
/// so that only code is searched for paths.
fn code_only(source: &str) -> String {
    let s: Vec<char> = source.chars().collect();
    let mut out = String::with_capacity(source.len());
    let mut i = 0;
    while i < s.len() {
        let at = |j: usize| s.get(j).copied();
        match s[i] {
            '/' if at(i + 1) == Some('/') => {
                while i < s.len() && s[i] != '\n' {
                    i += 1;
                }
                continue;
            }
            '/' if at(i + 1) == Some('*') => {
                let mut depth = 0;
                while i < s.len() {
                    if s[i] == '/' && at(i + 1) == Some('*') {
                        depth += 1;
                        i += 2;
                    } else if s[i] == '*' && at(i + 1) == Some('/') {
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
                continue;
            }
            'r' if matches!(at(i + 1), Some('"' | '#'))
                && !s
                    .get(i.wrapping_sub(1))
                    .is_some_and(|c| c.is_alphanumeric() || *c == '_') =>
            {
                let hashes = s[i + 1..].iter().take_while(|c| **c == '#').count();
                if s.get(i + 1 + hashes) == Some(&'"') {
                    let close: Vec<char> = std::iter::once('"')
                        .chain(std::iter::repeat_n('#', hashes))
                        .collect();
                    i += 2 + hashes;
                    while i < s.len() && !s[i..].starts_with(&close) {
                        i += 1;
                    }
                    i += close.len();
                    out.push(' ');
                    continue;
                }
            }
            '"' => {
                i += 1;
                while i < s.len() && s[i] != '"' {
                    i += if s[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push(' ');
                continue;
            }
            // A char literal ('x', '\n', '\''), not a lifetime ('a).
            '\'' if at(i + 1) == Some('\\') || at(i + 2) == Some('\'') => {
                i += 2;
                while i < s.len() && s[i] != '\'' {
                    i += if s[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push(' ');
                continue;
            }
            _ => {}
        }
        out.push(s[i]);
        i += 1;
    }
    out
}

fn identifier(code: &str) -> &str {
    let end = code
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(code.len());
    &code[..end]
}

/// The first segment of every item of the `{...}` group `group` starts with (nested groups
/// skipped): `{a::b, c::{d, e}, self}` gives `a`, `c`, `self`.
fn group_heads(group: &str) -> Vec<&str> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut item_expected = false;
    for (at, c) in group.char_indices() {
        match c {
            '{' => {
                depth += 1;
                item_expected = depth == 1;
            }
            '}' if depth == 1 => break,
            '}' => depth -= 1,
            ',' if depth == 1 => item_expected = true,
            c if item_expected && !c.is_whitespace() => {
                heads.push(identifier(&group[at..]));
                item_expected = false;
            }
            _ => {}
        }
    }
    heads
}

/// The top-level modules that `code` names as `crate::B` or `crate::{B, ...}`.
fn crate_paths(code: &str) -> BTreeSet<String> {
    let mut named = BTreeSet::new();
    for (at, _) in code.match_indices("crate::") {
        let before = code[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        let after = code[at + "crate::".len()..].trim_start();
        if after.starts_with('{') {
            named.extend(group_heads(after).into_iter().map(str::to_owned));
        } else {
            named.insert(identifier(after).to_owned());
        }
    }
    named
}

/// The top-level module a file under `src/` belongs to, if any (not `lib.rs`, `main.rs`).
fn owner(file: &Path, modules: &BTreeSet<String>) -> Option<String> {
    let relative = file.strip_prefix(SRC).ok()?;
    let first = relative.components().next()?.as_os_str().to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    modules.contains(name).then(|| name.to_owned())
}

fn import_graph() -> Graph {
    let modules = top_level_modules();
    let mut graph: Graph = modules
        .iter()
        .map(|m| (m.clone(), BTreeSet::new()))
        .collect();
    let mut files = Vec::new();
    rust_files(Path::new(SRC), &mut files);
    for file in files {
        let Some(from) = owner(&file, &modules) else {
            continue;
        };
        let source = std::fs::read_to_string(&file).expect("a readable source file");
        let edges: Vec<String> = crate_paths(&code_only(&source))
            .into_iter()
            .filter(|to| *to != from && modules.contains(to))
            .collect();
        graph.entry(from).or_default().extend(edges);
    }
    graph
}

fn render(graph: &Graph) -> String {
    let mut out = String::new();
    for (from, to) in graph {
        let to: Vec<&str> = to.iter().map(String::as_str).collect();
        let _ = writeln!(out, "  {from} -> {}", to.join(", "));
    }
    out
}

/// One cycle of the graph (its modules in order, the first repeated at the end), if any.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit<'g>(
        graph: &'g Graph,
        node: &'g str,
        path: &mut Vec<&'g str>,
        done: &mut BTreeSet<&'g str>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| *n == node) {
            let mut cycle: Vec<String> = path[at..].iter().map(|n| (*n).to_owned()).collect();
            cycle.push(node.to_owned());
            return Some(cycle);
        }
        if !done.insert(node) {
            return None;
        }
        path.push(node);
        for next in graph.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(graph, next, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|node| visit(graph, node, &mut Vec::new(), &mut done))
}

fn edges<'g>(graph: &'g Graph, from: &str) -> &'g BTreeSet<String> {
    graph
        .get(from)
        .unwrap_or_else(|| panic!("no top-level module {from} in src/lib.rs"))
}

#[test]
fn api_and_web_are_siblings_and_the_leaves_import_nothing() {
    let graph = import_graph();
    let mut wrong: Vec<String> = [
        ("api", "web"),
        ("web", "api"),
        ("api", "server"),
        ("web", "server"),
    ]
    .into_iter()
    .filter(|(from, to)| edges(&graph, from).contains(*to))
    .map(|(from, to)| format!("{from} -> {to}"))
    .collect();
    // The leaves import nothing; the pure math imports only `failure`, the leaf trait that
    // says what kind of error a `CalibError` is (no I/O, no HTTP in it).
    for (module, allowed) in [
        ("kinds", &[][..]),
        ("failure", &[][..]),
        ("text", &[][..]),
        ("calib", &["failure"][..]),
    ] {
        wrong.extend(
            edges(&graph, module)
                .iter()
                .filter(|to| !allowed.contains(&to.as_str()))
                .map(|to| format!("{module} -> {to}")),
        );
    }
    assert!(
        wrong.is_empty(),
        "imports that break the layout: {}\nthe import graph:\n{}",
        wrong.join(", "),
        render(&graph)
    );
}

#[test]
fn the_top_level_modules_import_each_other_without_a_cycle() {
    let graph = import_graph();
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "an import cycle: {}\nthe import graph:\n{}",
            cycle.join(" -> "),
            render(&graph)
        );
    }
}

#[test]
fn the_scanner_reads_grouped_imports_and_skips_comments_and_strings() {
    let code = code_only(
        "use crate::{\n    kinds::{Role, Step},\n    store::Store, self,\n};\n\
         // use crate::web;\n/* crate::api /* nested */ crate::api */\n\
         let s = \"crate::server\"; let r = r#\"crate::cli\"#; let c = '\"';\n\
         fn f<'a>(x: &'a str) -> crate::calib::Frame { my_crate::fleet::x() }\n",
    );
    let named: Vec<String> = crate_paths(&code).into_iter().collect();
    assert_eq!(named, ["calib", "kinds", "self", "store"], "{code}");
    let cycle = find_cycle(&Graph::from([
        ("a".into(), BTreeSet::from(["b".into()])),
        ("b".into(), BTreeSet::from(["c".into()])),
        ("c".into(), BTreeSet::from(["a".into()])),
    ]));
    assert_eq!(
        cycle.as_deref(),
        Some(&["a", "b", "c", "a"].map(String::from)[..])
    );
}
