//! The module graph of `src/`: no module imports a module that imports it back, directly or
//! through others. A module may use its own ancestors and descendants (the module tree);
//! between any other two, imports point one way. Read from the source text: every
//! `crate::…`, `super::…` and `self::…` path outside `#[cfg(test)]` code and comments.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every module file under `src/`, by its module path (the binary's `cli` left out).
fn modules(root: &Path) -> BTreeMap<Module, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).expect("read src") {
            let p = entry.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|e| e != "rs") || p.file_name().is_some_and(|n| n == "tests.rs") {
                continue;
            }
            let rel = p.strip_prefix(root).expect("under src").with_extension("");
            let mut m: Module = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            if m.last().is_some_and(|l| l == "mod") {
                m.pop();
            }
            if m == ["lib"] || m == ["main"] || m.first().is_some_and(|f| f == "cli") {
                continue;
            }
            let text = std::fs::read_to_string(&p).expect("read module");
            out.insert(m, text);
        }
    }
    out
}

/// The code of a module without its tests and comments.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]").next().unwrap_or("");
    body.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The paths a module's code names, each as its segments after `crate`, `super` or `self`
/// resolved against `m`; a brace group `a::{b, c::d}` gives `a::b` and `a::c`.
fn paths(m: &Module, code: &str) -> Vec<Module> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    for head in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(i) = code[from..].find(head) {
            let start = from + i;
            from = start + head.len();
            if start > 0 && ident(bytes[start - 1]) {
                continue;
            }
            let mut base: Module = match head {
                "crate::" => Vec::new(),
                "super::" => m[..m.len().saturating_sub(1)].to_vec(),
                _ => m.clone(),
            };
            let mut j = from;
            loop {
                let k = code[j..].find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).map_or(code.len(), |k| j + k);
                let seg = &code[j..k];
                if seg == "super" {
                    base.pop();
                } else if !seg.is_empty() {
                    base.push(seg.to_string());
                }
                if code[k..].starts_with("::{") {
                    let end = code[k..].find('}').map_or(code.len(), |e| k + e);
                    for item in code[k + 3..end].split(',') {
                        let first = item.trim().split("::").next().unwrap_or("").trim();
                        if !first.is_empty() {
                            let mut p = base.clone();
                            p.push(first.to_string());
                            out.push(p);
                        }
                    }
                    break;
                }
                if code[k..].starts_with("::") {
                    j = k + 2;
                    continue;
                }
                break;
            }
            out.push(base);
        }
    }
    out
}

/// The longest prefix of `path` that is a module.
fn resolve<'a>(mods: &'a BTreeMap<Module, String>, path: &[String]) -> Option<&'a Module> {
    (1..=path.len()).rev().find_map(|n| mods.get_key_value(&path[..n]).map(|(k, _)| k))
}

fn related(a: &Module, b: &Module) -> bool {
    a.starts_with(b) || b.starts_with(a)
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&root);
    assert!(mods.len() > 30, "found only {} modules under {}", mods.len(), root.display());
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, text) in &mods {
        for p in paths(m, &code(text)) {
            if let Some(t) = resolve(&mods, &p) {
                if !related(m, t) {
                    edges.entry(m.clone()).or_default().insert(t.clone());
                }
            }
        }
    }
    // The sources import nothing of the server, which imports them.
    let source: Module = vec!["source".into()];
    assert!(edges.iter().any(|(a, bs)| a.starts_with(&["serve".to_string()]) && bs.iter().any(|b| b.starts_with(&source))));
    let mut cycles = Vec::new();
    for (a, bs) in &edges {
        for b in bs {
            // Is `a` reachable from `b`?
            let (mut seen, mut stack) = (BTreeSet::new(), vec![b.clone()]);
            while let Some(x) = stack.pop() {
                for y in edges.get(&x).into_iter().flatten() {
                    if seen.insert(y.clone()) {
                        stack.push(y.clone());
                    }
                }
            }
            if seen.contains(a) {
                cycles.push(format!("{} -> {}", a.join("::"), b.join("::")));
            }
        }
    }
    assert!(cycles.is_empty(), "import loops: {cycles:?}");
}
