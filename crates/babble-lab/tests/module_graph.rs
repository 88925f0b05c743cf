//! No module of any crate imports a module that imports it back (ARCHITECTURE.md's
//! "dependencies point one way", within a crate as between crates).
//!
//! A module's references are the `crate::...` and `super::...` paths in its file outside
//! comments and its `#[cfg(test)]` part, `use crate::{a, b::c}` groups included, each resolved
//! to the longest module path it starts with; a reference to an ancestor (`super::Item` from a
//! child) is not an edge, since a parent holding its children is how modules nest.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every module of the `src` folder with its file's text.
fn modules(src: &Path) -> BTreeMap<Module, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(src).unwrap().with_extension("");
                let mut m: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                    m.pop();
                }
                out.insert(m, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    out
}

/// The text without line comments and without everything from the first `#[cfg(test)]`.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The `::`-separated identifiers at the start of `s`, and the rest after them.
fn path_at(s: &str) -> (Vec<String>, &str) {
    let mut parts = Vec::new();
    let mut rest = s;
    loop {
        let end = rest.find(|c: char| !is_ident(c)).unwrap_or(rest.len());
        if end == 0 {
            break;
        }
        parts.push(rest[..end].to_string());
        rest = &rest[end..];
        match rest.strip_prefix("::") {
            Some(r) if r.starts_with(is_ident) => rest = r,
            _ => break,
        }
    }
    (parts, rest)
}

/// The paths `crate::...` / `super::...` of `code`, absolute from the crate root, each group
/// `{a, b::c}` expanded to its items' paths.
fn references(module: &Module, code: &str) -> Vec<Module> {
    let mut out = Vec::new();
    for (at, _) in code.match_indices("crate::").chain(code.match_indices("super::")) {
        if code[..at].ends_with(is_ident) {
            continue;
        }
        let (mut path, rest) = path_at(&code[at..]);
        let mut base: Module = Vec::new();
        if path.first().map(String::as_str) == Some("crate") {
            path.remove(0);
        } else {
            base = module.clone();
            while path.first().map(String::as_str) == Some("super") {
                path.remove(0);
                base.pop();
            }
        }
        base.extend(path);
        match rest.strip_prefix("::{") {
            Some(group) => {
                let (mut depth, mut item_start, mut items) = (0, 0, Vec::new());
                for (i, c) in group.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => {
                            items.push(&group[item_start..i]);
                            break;
                        }
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            items.push(&group[item_start..i]);
                            item_start = i + 1;
                        }
                        _ => {}
                    }
                }
                for item in items {
                    let mut p = base.clone();
                    p.extend(path_at(item.trim()).0);
                    out.push(p);
                }
            }
            None => out.push(base),
        }
    }
    out
}

/// The pairs of modules of `src` that import each other.
fn mutual_imports(src: &Path) -> Vec<(String, String)> {
    let mods = modules(src);
    let mut edges: BTreeMap<&Module, BTreeSet<&Module>> = BTreeMap::new();
    for (m, text) in &mods {
        for r in references(m, &code_of(text)) {
            let target =
                (1..=r.len()).rev().map(|k| &r[..k]).find_map(|p| mods.get_key_value(p).map(|e| e.0));
            if let Some(t) = target.filter(|t| *t != m && !m.starts_with(t)) {
                edges.entry(m).or_default().insert(t);
            }
        }
    }
    let mut pairs = Vec::new();
    for (a, targets) in &edges {
        for b in targets {
            if a < b && edges.get(b).is_some_and(|t| t.contains(a)) {
                pairs.push((a.join("::"), b.join("::")));
            }
        }
    }
    pairs
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let mut cycles = Vec::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let src = entry.unwrap().path().join("src");
        if src.is_dir() {
            let name = src.parent().unwrap().file_name().unwrap().to_string_lossy().into_owned();
            cycles.extend(mutual_imports(&src).into_iter().map(|(a, b)| format!("{name}: {a} <-> {b}")));
        }
    }
    assert!(cycles.is_empty(), "modules importing each other: {cycles:?}");
}

#[test]
fn a_pair_of_modules_importing_each_other_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir(src.join("outer")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod a;\npub mod outer;\n").unwrap();
    std::fs::write(src.join("a.rs"), "use crate::outer::{inner::Thing, Other};\n").unwrap();
    std::fs::write(src.join("outer/mod.rs"), "pub mod inner;\npub struct Other;\n").unwrap();
    std::fs::write(src.join("outer/inner.rs"), "// crate::a in a comment is no import\npub struct Thing;\n")
        .unwrap();
    assert!(mutual_imports(src).is_empty(), "a comment and a parent are no edges");
    std::fs::write(src.join("outer/inner.rs"), "pub struct Thing(super::super::a::A);\n").unwrap();
    assert_eq!(mutual_imports(src), vec![("a".to_string(), "outer::inner".to_string())]);
}
