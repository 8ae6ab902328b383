//! An independent, plain reading of the sources' imports for the structure tests: the files
//! under `src/`, the file of a module path, and the files a file's `crate::` and `super::`
//! paths name.

#![allow(dead_code)]

use std::collections::BTreeSet;
use std::path::Path;

pub fn sources(dir: &Path, rel: &str, out: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            sources(&path, &format!("{rel}{name}/"), out);
        } else if name.ends_with(".rs") {
            out.push(format!("{rel}{name}"));
        }
    }
}

/// The file of a module path, if there is one.
pub fn file_of(module: &[&str], files: &BTreeSet<String>) -> Option<String> {
    if module.is_empty() {
        return Some("lib.rs".into());
    }
    let joined = module.join("/");
    [format!("{joined}.rs"), format!("{joined}/mod.rs")]
        .into_iter()
        .find(|f| files.contains(f))
}

/// An independent, simpler reading of what a file imports: every `crate::a::b::c` and
/// `super::x` path outside comments and tests, resolved to the deepest module it names.
pub fn imports(src: &Path, file: &str, files: &BTreeSet<String>) -> BTreeSet<String> {
    let text = std::fs::read_to_string(src.join(file)).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap();
    let here: Vec<&str> = {
        let stem = file.trim_end_matches(".rs").trim_end_matches("/mod");
        stem.split('/').collect()
    };
    let parent = &here[..here.len() - 1];
    let mut found = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        for (prefix, base) in [("crate::", &[][..]), ("super::", parent)] {
            for (i, _) in code.match_indices(prefix) {
                if code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue;
                }
                let rest = &code[i + prefix.len()..];
                let segments: Vec<&str> = rest
                    .split("::")
                    .map(|s| {
                        s.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                            .next()
                            .unwrap()
                    })
                    .take_while(|s| !s.is_empty())
                    .collect();
                let mut path: Vec<&str> = base.to_vec();
                path.extend(segments);
                while !path.is_empty() {
                    if let Some(f) = file_of(&path, files) {
                        found.insert(f);
                        break;
                    }
                    path.pop();
                }
            }
        }
    }
    found
}
