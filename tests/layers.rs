//! The modules' imports read as the layers of ARCHITECTURE.md's flow: no `crate::` path
//! points from a module to one above it, modules of one layer form no circle, the files of
//! one folder form none either (its `mod.rs`, the folder's front door, aside), and no source
//! file grows past 800 lines.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[path = "common/source_files.rs"]
mod source_files;

/// Top-level modules by layer, highest first (`main.rs` is above them all).
const LAYERS: &[&[&str]] = &[
    &["run"],
    &["suite", "report", "record"],
    &["eval"],
    &["learned", "classical"],
    &["data", "render", "scene"],
    &["geometry", "cache", "io", "stats", "progress", "check"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules that `text` names as `crate::<module>`, comments left out.
fn imports(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            // `locbench::crate::` never occurs; `$crate::` in macros would be skipped here.
            if !code[..i].ends_with('$') {
                found.insert(name);
            }
        }
    }
    found
}

/// Module -> (module it imports -> the files that do).
fn graph() -> BTreeMap<String, BTreeMap<String, Vec<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut g: BTreeMap<String, BTreeMap<String, Vec<String>>> = BTreeMap::new();
    for file in files {
        let rel = file
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let top = rel
            .split('/')
            .next()
            .unwrap()
            .trim_end_matches(".rs")
            .to_string();
        if top == "main" || top == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for m in imports(&text) {
            if m != top && layer_of(&m).is_some() {
                g.entry(top.clone())
                    .or_default()
                    .entry(m)
                    .or_default()
                    .push(rel.clone());
            }
        }
    }
    g
}

#[test]
fn every_module_has_a_layer() {
    for module in graph().keys() {
        assert!(
            layer_of(module).is_some(),
            "src/{module} is in no layer of tests/layers.rs"
        );
    }
}

#[test]
fn no_import_points_up_a_layer() {
    let mut up = Vec::new();
    for (from, to) in graph() {
        for (module, files) in to {
            if layer_of(&module) < layer_of(&from) {
                up.push(format!("{from} -> {module} in {files:?}"));
            }
        }
    }
    assert!(up.is_empty(), "imports up the layers:\n{}", up.join("\n"));
}

#[test]
fn modules_form_no_circle() {
    let g = graph();
    // Depth-first search from every module; a path back to the start is a circle.
    fn reaches(
        g: &BTreeMap<String, BTreeMap<String, Vec<String>>>,
        at: &str,
        target: &str,
        seen: &mut BTreeSet<String>,
        path: &mut Vec<String>,
    ) -> bool {
        for next in g.get(at).into_iter().flat_map(|m| m.keys()) {
            path.push(next.clone());
            if next == target || (seen.insert(next.clone()) && reaches(g, next, target, seen, path))
            {
                return true;
            }
            path.pop();
        }
        false
    }
    for start in g.keys() {
        let mut path = vec![start.clone()];
        if reaches(&g, start, start, &mut BTreeSet::new(), &mut path) {
            panic!("a circle of imports: {}", path.join(" -> "));
        }
    }
}

#[test]
fn no_source_file_is_over_800_lines() {
    let mut files = Vec::new();
    sources(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > 800).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split these along their seams: {long:?}");
}

#[test]
fn the_check_finds_an_import_up_and_ignores_comments() {
    let text = "use crate::run::plan; // crate::suite in a comment\nlet x = crate::io::f();";
    let found = imports(text);
    assert_eq!(found, BTreeSet::from(["io".to_string(), "run".to_string()]));
    assert!(layer_of("run") < layer_of("eval"), "run is above eval");
}

/// A circle in `edges` (file -> files it imports), as the path around it, if there is one.
fn circle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn walk(
        edges: &BTreeMap<String, BTreeSet<String>>,
        at: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == at) {
            let mut c = path[i..].to_vec();
            c.push(at.to_string());
            return Some(c);
        }
        if !done.insert(at.to_string()) {
            return None;
        }
        path.push(at.to_string());
        for next in edges.get(at).into_iter().flatten() {
            if let Some(c) = walk(edges, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    edges
        .keys()
        .find_map(|start| walk(edges, start, &mut Vec::new(), &mut done))
}

#[test]
fn the_files_of_one_folder_form_no_circle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    source_files::sources(&src, "", &mut all);
    let files: BTreeSet<String> = all.iter().cloned().collect();
    let folder = |f: &str| f.rsplit_once('/').map_or("", |(d, _)| d).to_string();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in all
        .iter()
        .filter(|f| !f.ends_with("mod.rs") && *f != "lib.rs" && *f != "main.rs")
    {
        let within: BTreeSet<String> = source_files::imports(&src, file, &files)
            .into_iter()
            .filter(|f| f != file && folder(f) == folder(file) && !f.ends_with("mod.rs"))
            .collect();
        edges.insert(file.clone(), within);
    }
    if let Some(c) = circle(&edges) {
        panic!(
            "files of one folder import each other in a circle: {}",
            c.join(" -> ")
        );
    }
}

#[test]
fn the_folder_check_finds_a_circle_of_three_files() {
    let edges: BTreeMap<String, BTreeSet<String>> = [
        ("a.rs", &["b.rs"][..]),
        ("b.rs", &["c.rs"][..]),
        ("c.rs", &["a.rs"][..]),
        ("d.rs", &["a.rs"][..]),
    ]
    .into_iter()
    .map(|(f, to)| (f.to_string(), to.iter().map(|t| t.to_string()).collect()))
    .collect();
    assert_eq!(circle(&edges).unwrap().len(), 4);
    let mut open = edges.clone();
    open.get_mut("c.rs").unwrap().clear();
    assert_eq!(circle(&open), None);
}
