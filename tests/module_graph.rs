//! The crate's top-level modules form a DAG (no module imports, directly or through others, a
//! module that imports it back).
//!
//! The graph is read off the source: an edge A → B for every `crate::B` path (`use crate::B::…`,
//! `use crate::{B, …}`, `$crate::B`, a path in an expression) in a file of module A (`src/A.rs`
//! or `src/A/…`), comments and string literals removed. Doc links are not imports and do not
//! count. `src/lib.rs` is the root and declares every module: it is left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The source without comments, string and character literals (replaced by spaces).
fn strip(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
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
        } else if c == b'r' && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#')) {
            // raw string r"…" or r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            i = j;
            out.push(' ');
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push(' ');
        } else if c == b'\'' {
            // a char literal ('x', '\n', '\u{..}') or a lifetime ('a): skip only literals
            let close = if b.get(i + 1) == Some(&b'\\') {
                (i + 2..b.len().min(i + 12)).find(|&k| b[k] == b'\'')
            } else if b.get(i + 2) == Some(&b'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(k) => {
                    i = k + 1;
                    out.push(' ');
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            // keep multi-byte characters whole
            let ch = src[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The top-level modules that `src` (one file, comments included) names through `crate::`.
fn crate_paths(src: &str) -> BTreeSet<String> {
    paths_after(src, "crate::")
}

/// The names that follow `needle` (a path prefix ending in `::`, e.g. `crate::physics::`) in
/// `src`, comments and literals removed.
fn paths_after(src: &str, needle: &str) -> BTreeSet<String> {
    let code = strip(src);
    let mut found = BTreeSet::new();
    let mut from = 0;
    while let Some(at) = code[from..].find(needle) {
        let start = from + at;
        from = start + needle.len();
        // `crate` must be a whole word (not `my_crate::`); `$crate` counts.
        if start > 0 && code[..start].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        let rest = code[from..].trim_start();
        if let Some(group) = rest.strip_prefix('{') {
            // use crate::{a, b::{c, d}, e as f}: the first name of each top-level item
            let mut depth = 0usize;
            let mut expect_name = true;
            let mut chars = group.char_indices().peekable();
            while let Some((k, ch)) = chars.next() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => expect_name = true,
                    c if expect_name && depth == 0 && is_ident(c) => {
                        let name: String =
                            group[k..].chars().take_while(|c| is_ident(*c)).collect();
                        for _ in 1..name.chars().count() {
                            chars.next();
                        }
                        found.insert(name);
                        expect_name = false;
                    }
                    _ => {}
                }
            }
        } else {
            let name: String = rest.chars().take_while(|c| is_ident(*c)).collect();
            if !name.is_empty() {
                found.insert(name);
            }
        }
    }
    found.remove("self");
    found
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable src directory") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module graph of the crate rooted at `src`: top-level module → the top-level modules it
/// names (itself excluded). Every top-level module is a key.
fn module_graph(src: &Path) -> Graph {
    graph_under(src, "lib.rs", "crate::")
}

/// The graph of the modules of the folder `src` (its files and sub-folders, `root` left out)
/// whose paths are named after `prefix`.
fn graph_under(src: &Path, root: &str, prefix: &str) -> Graph {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut graph = Graph::new();
    for file in files {
        let rel = file.strip_prefix(src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        if first == root {
            continue;
        }
        let module = first.trim_end_matches(".rs").to_string();
        let text = std::fs::read_to_string(&file).unwrap();
        let deps = graph.entry(module.clone()).or_default();
        for dep in paths_after(&text, prefix) {
            if dep != module {
                deps.insert(dep);
            }
        }
    }
    // Names that are not modules (items re-exported at the root, e.g. `crate::SimError`) are
    // not nodes: keep only edges between modules.
    let modules: BTreeSet<String> = graph.keys().cloned().collect();
    for deps in graph.values_mut() {
        deps.retain(|d| modules.contains(d));
    }
    graph
}

/// A cycle of `graph` (its modules in order, the first repeated at the end), if there is one.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    fn visit(
        node: &str,
        graph: &Graph,
        marks: &mut BTreeMap<String, Mark>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        marks.insert(node.to_string(), Mark::Open);
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            match marks.get(next.as_str()).copied().unwrap_or(Mark::New) {
                Mark::Open => {
                    let at = stack.iter().position(|s| s == next).unwrap();
                    let mut cycle = stack[at..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                Mark::New => {
                    if let Some(c) = visit(next, graph, marks, stack) {
                        return Some(c);
                    }
                }
                Mark::Done => {}
            }
        }
        stack.pop();
        marks.insert(node.to_string(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    for node in graph.keys() {
        if marks.get(node.as_str()).copied().unwrap_or(Mark::New) == Mark::New {
            let mut stack = Vec::new();
            if let Some(c) = visit(node, graph, &mut marks, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_crate_modules_form_a_dag() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let graph = module_graph(&src);
    assert!(graph.len() > 10, "read too few modules: {graph:?}");
    // The reader sees the real edges (a sample that the layering makes certain).
    assert!(graph["simulator"].contains("physics"), "{graph:?}");
    assert!(graph["env"].contains("simulator"), "{graph:?}");
    if let Some(cycle) = find_cycle(&graph) {
        panic!("module cycle: {}", cycle.join(" → "));
    }
    // The numeric layer is the bottom: it imports no other module of the crate.
    assert!(graph["num"].is_empty(), "num imports {:?}", graph["num"]);
    // The binding is the top: nothing imports it.
    for (m, deps) in &graph {
        assert!(!deps.contains("python"), "{m} imports the binding");
    }
}

fn graph_of(edges: &[(&str, &str)]) -> Graph {
    let mut g = Graph::new();
    for (a, b) in edges {
        g.entry(a.to_string()).or_default().insert(b.to_string());
        g.entry(b.to_string()).or_default();
    }
    g
}

#[test]
fn the_cycle_detector_finds_cycles_and_only_cycles() {
    let dag = graph_of(&[("a", "b"), ("b", "c"), ("a", "c"), ("d", "a")]);
    assert_eq!(find_cycle(&dag), None);
    let direct = graph_of(&[("a", "b"), ("b", "a")]);
    assert_eq!(find_cycle(&direct).unwrap(), ["a", "b", "a"]);
    let long = graph_of(&[("x", "a"), ("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]);
    assert_eq!(find_cycle(&long).unwrap(), ["a", "b", "c", "a"]);
}

#[test]
fn the_path_reader_sees_every_form_and_ignores_comments() {
    let src = r##"
        //! See [`crate::doc_only`] for details.
        use crate::alpha::{self, Thing};
        use crate::{beta, gamma::{delta, eps}, zeta as z};
        /* crate::in_block_comment */
        fn f() {
            let s = "crate::in_string";
            let r = r#"crate::in_raw_string"#;
            let c = 'c';
            let x = crate::eta::value() + $crate::theta::X; // crate::in_line_comment
            let y: &'static str = my_crate::not_this;
        }
    "##;
    let got: Vec<String> = crate_paths(src).into_iter().collect();
    assert_eq!(got, ["alpha", "beta", "eta", "gamma", "theta", "zeta"]);
}

/// The layers that the `//!` doc of `file` lists, bottom up: one bullet (`- …`) each, after the
/// line naming "layers"; a bullet's modules are the names of `modules` it puts in backticks
/// (`` [`name`] ``, `` [`mod@name`] ``, `` `name` ``) that no lower bullet names first.
fn documented_layers(file: &Path, modules: &BTreeSet<String>) -> Vec<BTreeSet<String>> {
    let text = std::fs::read_to_string(file).unwrap();
    let doc: Vec<&str> = text
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| l.trim_start_matches("//!").trim())
        .collect();
    let start = doc
        .iter()
        .position(|l| l.contains("layers"))
        .unwrap_or_else(|| panic!("{} names no layers", file.display()));
    let mut bullets: Vec<String> = Vec::new();
    for line in &doc[start + 1..] {
        if let Some(b) = line.strip_prefix("- ") {
            bullets.push(b.to_string());
        } else if line.is_empty() {
            if !bullets.is_empty() {
                break;
            }
        } else if let Some(last) = bullets.last_mut() {
            last.push(' ');
            last.push_str(line);
        }
    }
    let mut seen = BTreeSet::new();
    bullets
        .iter()
        .map(|b| {
            let layer: BTreeSet<String> = b
                .split('`')
                .skip(1)
                .step_by(2)
                .map(|name| name.trim_start_matches("mod@").to_string())
                .filter(|name| modules.contains(name) && !seen.contains(name))
                .collect();
            seen.extend(layer.iter().cloned());
            layer
        })
        .collect()
}

/// Every module of `graph` is in one documented layer, and every edge goes to the same layer
/// or a lower one.
fn check_layers(what: &str, graph: &Graph, layers: &[BTreeSet<String>]) {
    let level = |m: &str| layers.iter().position(|l| l.contains(m));
    for m in graph.keys() {
        assert!(
            level(m).is_some(),
            "{what}: module {m} is in no documented layer: {layers:?}"
        );
    }
    for (m, deps) in graph {
        for d in deps {
            assert!(
                level(d) <= level(m),
                "{what}: {m} (layer {:?}) imports {d} of a higher layer ({:?}): {layers:?}",
                level(m),
                level(d)
            );
        }
    }
}

#[test]
fn the_imports_follow_the_layers_that_lib_rs_documents() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let graph = module_graph(&src);
    let modules: BTreeSet<String> = graph.keys().cloned().collect();
    let layers = documented_layers(&src.join("lib.rs"), &modules);
    assert!(layers.len() > 5, "read too few layers: {layers:?}");
    check_layers("crate", &graph, &layers);
    // the physics floor is one layer above the arithmetic, and below every user of the model
    let level = |m: &str| layers.iter().position(|l| l.contains(m)).unwrap();
    assert!(level("num") < level("physics") && level("physics") < level("simulator"));
    // and its own modules follow the layers that src/physics/mod.rs documents
    let physics = graph_under(&src.join("physics"), "mod.rs", "crate::physics::");
    let names: BTreeSet<String> = physics.keys().cloned().collect();
    assert!(
        names.contains("dynamics") && names.contains("command"),
        "{names:?}"
    );
    assert!(physics["dynamics"].contains("aero"), "{physics:?}");
    let layers = documented_layers(&src.join("physics/mod.rs"), &names);
    check_layers("physics", &physics, &layers);
    if let Some(cycle) = find_cycle(&physics) {
        panic!("physics module cycle: {}", cycle.join(" → "));
    }
}

#[test]
fn the_layer_check_refuses_an_import_from_above() {
    let graph = graph_of(&[("top", "bottom"), ("bottom", "top")]);
    let layers = vec![
        BTreeSet::from(["bottom".to_string()]),
        BTreeSet::from(["top".to_string()]),
    ];
    let caught = std::panic::catch_unwind(|| check_layers("test", &graph, &layers));
    assert!(caught.is_err());
    let down = graph_of(&[("top", "bottom")]);
    check_layers("test", &down, &layers);
}
