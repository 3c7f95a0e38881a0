//! The layout rules of docs/ARCHITECTURE.md, checked from the source text so they stay true:
//! no two modules of a crate import each other (directly or round a longer circle), no file in
//! `crates/*/src` over 650 lines and no function over 120. A module is a file (`a/b.rs` and
//! `a/b/mod.rs` are `a::b`); it depends on the modules its `crate::` and `super::` paths name.
//! A child naming its own ancestor is not a dependency (it is inside it).
//!
//! A file or function over a limit fails the test unless it is listed in `OVER_LIMIT` (empty
//! today), and so does a listed one that is no longer over.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 650;
const MAX_FN_LINES: usize = 120;

/// Known exceptions, as `crate: file` or `crate: file: fn name`: none today. An entry is a
/// debt, to be paid off; the test fails when a listed one is no longer over.
const OVER_LIMIT: &[&str] = &[];

type Module = Vec<String>;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Module = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The text without comments and string literals' contents (a path in a doc comment or a
/// message is not an import).
fn code_of(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < b.len() {
        if b[i] == '/' && b.get(i + 1) == Some(&'/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if b[i] == '/' && b.get(i + 1) == Some(&'*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                if b[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if b[i] == '"' {
            out.push('"');
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                if b.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            out.push('"');
            i += 1;
        } else if b[i] == '\'' && b.get(i + 2) == Some(&'\'') {
            // A char literal such as '{' must not count as a brace.
            out.push_str("' '");
            i += 3;
        } else if b[i] == '\'' && b.get(i + 1) == Some(&'\\') {
            out.push_str("' '");
            i += 2;
            while i < b.len() && b[i] != '\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    out
}

/// Every path starting with `crate::` or `super::`, with `use x::{a, b::c}` groups expanded
/// one level (enough to name the module each item comes from).
fn paths(code: &str) -> Vec<(String, Vec<String>)> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut found = Vec::new();
    let text = code;
    for root in ["crate", "super"] {
        let mut from = 0;
        while let Some(k) = text[from..].find(root) {
            let start = from + k;
            from = start + root.len();
            let before = text[..start].chars().last();
            if before.is_some_and(|c| ident(c) || c == ':') {
                continue;
            }
            let rest = &text[start + root.len()..];
            if !rest.starts_with("::") {
                continue;
            }
            // Segments until the path ends; a group `{...}` gives one path per item.
            let mut segs = Vec::new();
            let mut r = &rest[2..];
            loop {
                if r.starts_with('{') {
                    let end = r.find('}').unwrap_or(r.len());
                    for item in r[1..end].split(',') {
                        let head: String = item.trim().chars().take_while(|&c| ident(c)).collect();
                        if !head.is_empty() {
                            let mut p = segs.clone();
                            p.push(head);
                            found.push((root.to_string(), p));
                        }
                    }
                    break;
                }
                let seg: String = r.chars().take_while(|&c| ident(c)).collect();
                if seg.is_empty() {
                    found.push((root.to_string(), segs));
                    break;
                }
                r = &r[seg.len()..];
                segs.push(seg);
                if r.starts_with("::") {
                    r = &r[2..];
                } else {
                    found.push((root.to_string(), segs));
                    break;
                }
            }
        }
    }
    found
}

fn dependencies(mods: &BTreeSet<Module>, me: &Module, code: &str) -> BTreeSet<Module> {
    let mut out = BTreeSet::new();
    for (root, mut segs) in paths(code) {
        // `super` of a::b is a, for a file module (a/b.rs) and a directory one (a/b/mod.rs).
        let mut start: Module = if root == "crate" {
            Vec::new()
        } else {
            me[..me.len().saturating_sub(1)].to_vec()
        };
        while segs.first().is_some_and(|s| s == "super") {
            segs.remove(0);
            start.pop();
        }
        segs.retain(|s| s != "self");
        let mut best = None;
        for i in 1..=segs.len() {
            let mut cand = start.clone();
            cand.extend(segs[..i].iter().cloned());
            if mods.contains(&cand) {
                best = Some(cand);
            }
        }
        if let Some(t) = best {
            if &t != me && !me.starts_with(&t) {
                out.insert(t);
            }
        }
    }
    out
}

/// Strongly connected components of more than one module (Tarjan).
fn circles(graph: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<Module>> {
    struct State<'a> {
        graph: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<Module, usize>,
        low: BTreeMap<Module, usize>,
        stack: Vec<Module>,
        on: BTreeSet<Module>,
        found: Vec<Vec<Module>>,
    }
    fn visit(s: &mut State, v: &Module) {
        let n = s.index.len();
        s.index.insert(v.clone(), n);
        s.low.insert(v.clone(), n);
        s.stack.push(v.clone());
        s.on.insert(v.clone());
        for w in s.graph.get(v).into_iter().flatten() {
            if !s.index.contains_key(w) {
                visit(s, w);
                let l = s.low[v].min(s.low[w]);
                s.low.insert(v.clone(), l);
            } else if s.on.contains(w) {
                let l = s.low[v].min(s.index[w]);
                s.low.insert(v.clone(), l);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = s.stack.pop().unwrap();
                s.on.remove(&w);
                comp.push(w.clone());
                if &w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.found.push(comp);
            }
        }
    }
    let mut s = State {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        found: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.found
}

/// (name, first line, length) of every function longer than `limit` lines.
fn long_functions(code: &str, limit: usize) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub(super) "))
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        let t = t.strip_prefix("const ").unwrap_or(t);
        let t = t.strip_prefix("unsafe ").unwrap_or(t);
        let Some(rest) = t.strip_prefix("fn ") else {
            i += 1;
            continue;
        };
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut started, mut j) = (0i64, false, i);
        while j < lines.len() {
            depth += lines[j].matches('{').count() as i64 - lines[j].matches('}').count() as i64;
            started |= lines[j].contains('{');
            if (started && depth <= 0) || (!started && lines[j].trim_end().ends_with(';')) {
                break;
            }
            j += 1;
        }
        if started && j - i + 1 > limit {
            found.push((name, i + 1, j - i + 1));
        }
        i = if started { j + 1 } else { i + 1 };
    }
    found
}

#[test]
fn no_module_circles_and_no_file_or_function_over_the_limits() {
    let root = workspace();
    let mut problems = Vec::new();
    let mut over = BTreeSet::new();
    let mut crates: Vec<_> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .collect();
    crates.sort_by_key(|e| e.path());
    for c in crates {
        let name = c.file_name().to_string_lossy().into_owned();
        let src = c.path().join("src");
        if !src.is_dir() {
            continue;
        }
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let mods: BTreeSet<Module> = files.iter().map(|f| module_of(&src, f)).collect();
        let mut graph = BTreeMap::new();
        for f in &files {
            let text = std::fs::read_to_string(f).unwrap();
            let code = code_of(&text);
            let me = module_of(&src, f);
            graph.insert(me.clone(), dependencies(&mods, &me, &code));
            let rel = f.strip_prefix(c.path()).unwrap().display().to_string();
            if text.lines().count() > MAX_FILE_LINES {
                over.insert(format!("{name}: {rel}"));
            }
            for (fname, _, _) in long_functions(&code, MAX_FN_LINES) {
                over.insert(format!("{name}: {rel}: fn {fname}"));
            }
        }
        for comp in circles(&graph) {
            let names: Vec<String> = comp.iter().map(|m| m.join("::")).collect();
            problems.push(format!(
                "{name}: modules that import each other: {}",
                names.join(", ")
            ));
        }
    }
    let allowed: BTreeSet<String> = OVER_LIMIT.iter().map(|s| s.to_string()).collect();
    for o in over.difference(&allowed) {
        problems.push(format!(
            "{o}: over the limit ({MAX_FILE_LINES} lines a file, {MAX_FN_LINES} a function)"
        ));
    }
    for o in allowed.difference(&over) {
        problems.push(format!(
            "{o}: no longer over the limit; remove it from OVER_LIMIT"
        ));
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker itself: a circle of two modules through a `use` group, a child's `super::`
/// that is not a dependency, and a long function found by its braces.
#[test]
fn the_checker_finds_a_circle_and_a_long_function() {
    let mods: BTreeSet<Module> = [vec![], vec!["a".to_string()], vec!["b".to_string()]]
        .into_iter()
        .collect();
    let a = dependencies(&mods, &vec!["a".into()], "use crate::{b::X, c};");
    let b = dependencies(&mods, &vec!["b".into()], "fn f() { super::a::g(); }");
    let graph: BTreeMap<Module, BTreeSet<Module>> =
        [(vec!["a".to_string()], a), (vec!["b".to_string()], b)]
            .into_iter()
            .collect();
    assert_eq!(circles(&graph).len(), 1);
    let child = dependencies(
        &mods,
        &vec!["a".into()],
        &code_of("use crate::a::Y; // crate::b"),
    );
    assert!(child.is_empty(), "{child:?}");
    let body = format!("fn long() {{\n{}}}\n", "    let x = '{';\n".repeat(130));
    assert_eq!(long_functions(&code_of(&body), MAX_FN_LINES).len(), 1);
}
