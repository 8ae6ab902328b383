//! The code behind a cached stage, derived from the sources themselves: the files a module
//! can reach through its paths (`crate::`, `super::`, `self::`, its child modules and what
//! `use` brings in), and the versions of the crates those files name, with everything those
//! crates depend on, from `Cargo.lock`. A stage's key holds the digest of both, so that no
//! edit to code a stage runs, and no upgrade of a crate it computes with, leaves a stale
//! output in the cache.
//!
//! The build script includes this file (`build.rs`) and writes the digest of every module
//! into the library; it uses only std, blake3 and toml so that it compiles in both places.
//! The analysis is conservative: a path that might name a module counts as reaching it, and a
//! file reaches every module its code names. Code under `#[cfg(test)]` reaches nothing, but
//! it is part of its file's text, so editing a test recomputes what the file's stage made.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// One module's code: every file it reaches (itself included), and the digest of them all
/// with the crates those files name and all they depend on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModuleCode {
    pub module: String,
    pub files: Vec<String>,
    pub digest: String,
}

/// The code of every module of the crate at `root` (which holds `src/lib.rs`, `Cargo.toml`
/// and `Cargo.lock`), by module path without the crate's name (`learned::train`).
pub fn modules(root: &Path) -> Result<BTreeMap<String, ModuleCode>, String> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()));
    let mut texts = BTreeMap::new();
    collect_sources(&root.join("src"), "", &mut texts)?;
    texts.remove("main.rs"); // the binary's root: not part of the library
    let manifest: toml::Table =
        toml::from_str(&read(&root.join("Cargo.toml"))?).map_err(|e| format!("Cargo.toml: {e}"))?;
    let lock: toml::Table =
        toml::from_str(&read(&root.join("Cargo.lock"))?).map_err(|e| format!("Cargo.lock: {e}"))?;
    Ok(analyse(&texts, &manifest, &lock))
}

fn collect_sources(
    dir: &Path,
    rel: &str,
    out: &mut BTreeMap<String, String>,
) -> Result<(), String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| e.to_string())?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        let rel_path = format!("{rel}{name}");
        if path.is_dir() {
            collect_sources(&path, &format!("{rel_path}/"), out)?;
        } else if name.ends_with(".rs") {
            let text =
                std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            out.insert(rel_path, text);
        }
    }
    Ok(())
}

/// The module path of a source file (`learned/mod.rs` -> `learned`, `lib.rs` -> ``).
fn module_of(file: &str) -> String {
    let stem = file.trim_end_matches(".rs");
    let stem = stem
        .strip_suffix("/mod")
        .unwrap_or(if stem == "lib" { "" } else { stem });
    stem.replace('/', "::")
}

/// [`modules`] on texts already read: `texts` by path under `src/`.
pub fn analyse(
    texts: &BTreeMap<String, String>,
    manifest: &toml::Table,
    lock: &toml::Table,
) -> BTreeMap<String, ModuleCode> {
    let files: BTreeMap<String, &str> = texts.keys().map(|f| (module_of(f), f.as_str())).collect();
    let deps = manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .cloned()
        .unwrap_or_default();
    // A dependency as code names it (`linfa_clustering`) -> its package and its manifest entry.
    let externs: BTreeMap<String, (String, String)> = deps
        .iter()
        .map(|(name, spec)| {
            let package = spec.get("package").and_then(|p| p.as_str()).unwrap_or(name);
            (
                name.replace('-', "_"),
                (package.to_string(), spec.to_string()),
            )
        })
        .collect();
    let mut edges: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    let mut names: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    let mut defined: BTreeMap<String, BTreeSet<&str>> = BTreeMap::new();
    let mut implemented: Vec<(String, &str)> = Vec::new();
    for (module, file) in &files {
        let tokens = without_tests(&tokens(&texts[*file]));
        let (reached, crates) = reaches(module, &tokens, &files, &externs);
        edges.insert(file, reached);
        names.insert(file, crates);
        for name in definitions(&tokens) {
            defined.entry(name).or_default().insert(file);
        }
        implemented.extend(impl_targets(&tokens).into_iter().map(|t| (t, *file)));
    }
    // Methods are called without a path: a file that defines a type or trait reaches every
    // file with an `impl` block for it (of any type or trait of that name, to be safe).
    for (name, impl_file) in implemented {
        for def_file in defined.get(&name).into_iter().flatten() {
            if *def_file != impl_file {
                edges
                    .get_mut(def_file)
                    .expect("every file has edges")
                    .insert(impl_file.to_string());
            }
        }
    }
    let packages = lock_packages(lock);
    let this = manifest
        .get("package")
        .and_then(|p| p.get("name"))
        .and_then(|n| n.as_str());
    let root_deps = packages
        .iter()
        .find(|p| p.source.is_none() && Some(p.name.as_str()) == this)
        .map(|p| p.dependencies.clone())
        .unwrap_or_default();
    let mut out = BTreeMap::new();
    for (module, file) in &files {
        // Files reached, transitively.
        let mut seen = BTreeSet::from([file.to_string()]);
        let mut todo = vec![file.to_string()];
        while let Some(f) = todo.pop() {
            for next in &edges[f.as_str()] {
                if seen.insert(next.clone()) {
                    todo.push(next.clone());
                }
            }
        }
        let named: BTreeSet<&String> = seen.iter().flat_map(|f| &names[f.as_str()]).collect();
        let mut crates = BTreeSet::new();
        let mut specs = Vec::new();
        for lib in named {
            let (package, spec) = &externs[lib];
            specs.push(format!("{lib} = {spec}"));
            let start = root_deps
                .iter()
                .find(|d| d.split(' ').next() == Some(package.as_str()))
                .cloned()
                .unwrap_or_else(|| package.clone());
            with_dependencies(&packages, &start, &mut crates);
        }
        let mut hasher = blake3::Hasher::new();
        for f in &seen {
            let text = &texts[f];
            hasher.update(format!("{f}\n{}\n", text.len()).as_bytes());
            hasher.update(text.as_bytes());
        }
        for line in specs.iter().chain(&crates) {
            hasher.update(line.as_bytes());
            hasher.update(b"\n");
        }
        out.insert(
            module.clone(),
            ModuleCode {
                module: module.clone(),
                files: seen.into_iter().collect(),
                digest: hasher.finalize().to_hex()[..32].to_string(),
            },
        );
    }
    out
}

struct Package {
    name: String,
    version: String,
    source: Option<String>,
    dependencies: Vec<String>,
}

fn lock_packages(lock: &toml::Table) -> Vec<Package> {
    let list = lock.get("package").and_then(|p| p.as_array());
    list.into_iter()
        .flatten()
        .filter_map(|p| {
            let s = |k: &str| p.get(k).and_then(|v| v.as_str()).map(str::to_string);
            Some(Package {
                name: s("name")?,
                version: s("version")?,
                source: s("source"),
                dependencies: p
                    .get("dependencies")
                    .and_then(|d| d.as_array())
                    .into_iter()
                    .flatten()
                    .filter_map(|d| d.as_str().map(str::to_string))
                    .collect(),
            })
        })
        .collect()
}

/// Adds `name version` of the package a lock-file dependency entry (`name`, `name version`
/// or `name version (source)`) names, and of everything it depends on.
fn with_dependencies(packages: &[Package], entry: &str, out: &mut BTreeSet<String>) {
    let mut parts = entry.split(' ');
    let name = parts.next().unwrap_or_default();
    let version = parts.next();
    let Some(p) = packages
        .iter()
        .find(|p| p.name == name && version.is_none_or(|v| v == p.version))
    else {
        return;
    };
    if out.insert(format!("{} {}", p.name, p.version)) {
        for d in &p.dependencies {
            with_dependencies(packages, d, out);
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Ident(String),
    PathSep,
    Punct(char),
}

/// The code's identifiers, `::` and punctuation, without comments, strings and characters.
fn tokens(text: &str) -> Vec<Token> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i + 1, 0);
        } else if ch == 'r' && (next == Some('"') || next == Some('#')) && raw_string_at(&c, i) {
            let mut hashes = 0;
            i += 1;
            while c[i] == '#' {
                hashes += 1;
                i += 1;
            }
            i = skip_string(&c, i + 1, hashes);
        } else if ch == '\'' {
            // A character ('x', '\n', '\u{..}') or a lifetime ('a).
            if next == Some('\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(Token::Ident(c[start..i].iter().collect()));
        } else if ch == ':' && next == Some(':') {
            out.push(Token::PathSep);
            i += 2;
        } else {
            if !ch.is_whitespace() {
                out.push(Token::Punct(ch));
            }
            i += 1;
        }
    }
    out
}

fn raw_string_at(c: &[char], i: usize) -> bool {
    let before_ok = i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_');
    let mut j = i + 1;
    while j < c.len() && c[j] == '#' {
        j += 1;
    }
    before_ok && c.get(j) == Some(&'"')
}

/// The index after the string whose body starts at `i` (a raw string when `hashes` > 0 or
/// after `r`; escapes count only in plain strings, which is harmless for raw ones here).
fn skip_string(c: &[char], mut i: usize, hashes: usize) -> usize {
    while i < c.len() {
        if c[i] == '\\' && hashes == 0 {
            i += 2;
            continue;
        }
        if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        i += 1;
    }
    i
}

fn ident(t: Option<&Token>) -> Option<&str> {
    match t {
        Some(Token::Ident(s)) => Some(s),
        _ => None,
    }
}

/// The files that the code of `module` reaches and the dependencies it names.
fn reaches(
    module: &str,
    tokens: &[Token],
    files: &BTreeMap<String, &str>,
    externs: &BTreeMap<String, (String, String)>,
) -> (BTreeSet<String>, BTreeSet<String>) {
    let here: Vec<String> = match module {
        "" => vec![],
        m => m.split("::").map(str::to_string).collect(),
    };
    let is_module = |p: &[String]| files.contains_key(&p.join("::"));
    let children_of = |p: &[String]| -> Vec<String> {
        let prefix = format!("{}::", p.join("::"));
        files
            .keys()
            .filter_map(|m| match p.is_empty() {
                true => Some(m.as_str()),
                false => m.strip_prefix(&prefix),
            })
            .filter(|rest| !rest.is_empty() && !rest.contains("::"))
            .map(str::to_string)
            .collect()
    };
    // Names that stand for modules in this file besides its children: what `use` brought in.
    let mut aliases: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut paths: Vec<Vec<String>> = Vec::new();
    let mut crates = BTreeSet::new();
    // Two passes, so that an alias `use`d below its first use still counts.
    for _ in 0..2 {
        paths.clear();
        let mut i = 0;
        while i < tokens.len() {
            let starts_path = i == 0 || tokens[i - 1] != Token::PathSep;
            let followed = tokens.get(i + 1) == Some(&Token::PathSep);
            let Some(name) = ident(tokens.get(i)).filter(|_| starts_path) else {
                i += 1;
                continue;
            };
            let child = [here.clone(), vec![name.to_string()]].concat();
            let base = match name {
                "crate" => Some(vec![]),
                "super" => Some(here[..here.len().saturating_sub(1)].to_vec()),
                "self" => Some(here.clone()),
                _ if is_module(&child) => Some(child),
                _ => aliases.get(name).cloned(),
            };
            match base {
                Some(base) if followed => i = use_tree(&tokens, i + 1, base, &mut paths),
                _ => {
                    let after_use = i > 0 && ident(tokens.get(i - 1)) == Some("use");
                    if externs.contains_key(name) && (followed || after_use) {
                        crates.insert(name.to_string());
                    }
                    i += 1;
                }
            }
        }
        for p in &paths {
            match p.split_last() {
                // A glob brings in the child modules of what it names.
                Some((last, prefix)) if last == "*" => {
                    for c in children_of(prefix) {
                        aliases.insert(c.clone(), [prefix.to_vec(), vec![c]].concat());
                    }
                }
                Some((last, _)) if is_module(p) => {
                    aliases.insert(last.clone(), p.clone());
                }
                _ => {}
            }
        }
    }
    let mut reached = BTreeSet::new();
    for p in &paths {
        // The deepest module the path names.
        let depth = (0..=p.len())
            .rev()
            .find(|&n| is_module(&p[..n]))
            .unwrap_or(0);
        if let Some(f) = files.get(&p[..depth].join("::")) {
            reached.insert(f.to_string());
        }
    }
    (reached, crates)
}

/// The names of the types and traits `tokens` define.
fn definitions(tokens: &[Token]) -> Vec<String> {
    tokens
        .windows(2)
        .filter_map(|w| match w {
            [Token::Ident(kw), Token::Ident(name)]
                if matches!(kw.as_str(), "struct" | "enum" | "trait" | "type" | "union") =>
            {
                Some(name.clone())
            }
            _ => None,
        })
        .collect()
}

/// The types and traits that `impl` blocks in `tokens` are for: in `impl<T> Trait for
/// Type<T>`, both `Trait` and `Type` (the last segment of each path).
fn impl_targets(tokens: &[Token]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, t) in tokens.iter().enumerate() {
        // An item, not `impl Trait` in a type (which follows `->`, `:`, `(`, `,`, `<`, `&`).
        let item = match i.checked_sub(1).map(|k| &tokens[k]) {
            None => true,
            Some(Token::Punct(c)) => matches!(c, '}' | ';' | ']' | '{'),
            Some(Token::Ident(w)) => w == "unsafe",
            Some(Token::PathSep) => false,
        };
        if *t != Token::Ident("impl".into()) || !item {
            continue;
        }
        let mut j = i + 1;
        // Generic parameters, nested brackets included.
        if tokens.get(j) == Some(&Token::Punct('<')) {
            let mut depth = 0;
            while j < tokens.len() {
                match tokens[j] {
                    Token::Punct('<') => depth += 1,
                    Token::Punct('>') => {
                        depth -= 1;
                        if depth == 0 {
                            j += 1;
                            break;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
        }
        // The header up to the block: the last identifier of each path at bracket depth 0.
        let mut depth = 0;
        let mut last: Option<&String> = None;
        while j < tokens.len() {
            match &tokens[j] {
                Token::Punct('{') | Token::Punct(';') if depth == 0 => break,
                Token::Ident(w) if w == "where" && depth == 0 => break,
                Token::Punct('<') | Token::Punct('(') | Token::Punct('[') => depth += 1,
                Token::Punct('>') | Token::Punct(')') | Token::Punct(']') => depth -= 1,
                Token::Ident(w) if w == "for" && depth == 0 => out.extend(last.take().cloned()),
                Token::Ident(w) if depth == 0 && w != "dyn" && w != "mut" => last = Some(w),
                _ => {}
            }
            j += 1;
        }
        out.extend(last.cloned());
    }
    out
}

/// Reads the rest of a path or use tree after its first segment (`tokens[i]` is what follows
/// it), starting at module `base`; pushes every path it names. Returns the index after it.
fn use_tree(
    tokens: &[Token],
    mut i: usize,
    base: Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    let mut path = base;
    loop {
        if tokens.get(i) != Some(&Token::PathSep) {
            out.push(path);
            return i;
        }
        match tokens.get(i + 1) {
            Some(Token::Ident(s)) if s == "self" => {
                i += 2;
            }
            Some(Token::Ident(s)) if s == "super" => {
                path.pop();
                i += 2;
            }
            Some(Token::Ident(s)) => {
                path.push(s.clone());
                i += 2;
            }
            Some(Token::Punct('{')) => {
                i += 2;
                out.push(path.clone());
                while i < tokens.len() && tokens[i] != Token::Punct('}') {
                    match &tokens[i] {
                        Token::Ident(s) if s == "self" => {
                            out.push(path.clone());
                            i += 1;
                        }
                        Token::Ident(s) => {
                            let sub = [path.clone(), vec![s.clone()]].concat();
                            i = use_tree(tokens, i + 1, sub, out);
                        }
                        _ => i += 1,
                    }
                }
                return i + 1;
            }
            Some(Token::Punct('*')) => {
                path.push("*".into());
                out.push(path);
                return i + 2;
            }
            _ => {
                out.push(path);
                return i + 1;
            }
        }
    }
}

/// The tokens without `#[cfg(test)]` items (a test module or function and its braces).
fn without_tests(tokens: &[Token]) -> Vec<Token> {
    let attr: Vec<Token> = "# [ cfg ( test ) ]"
        .split(' ')
        .map(|s| match s {
            "cfg" | "test" => Token::Ident(s.to_string()),
            p => Token::Punct(p.chars().next().unwrap_or(' ')),
        })
        .collect();
    let mut out = Vec::with_capacity(tokens.len());
    let mut i = 0;
    while i < tokens.len() {
        if tokens[i..].starts_with(&attr) {
            // Skip to the item's first brace (or its `;`), then past the matching one.
            let mut j = i + attr.len();
            while j < tokens.len() && !matches!(tokens[j], Token::Punct('{') | Token::Punct(';')) {
                j += 1;
            }
            if tokens.get(j) == Some(&Token::Punct('{')) {
                let mut depth = 0;
                while j < tokens.len() {
                    match tokens[j] {
                        Token::Punct('{') => depth += 1,
                        Token::Punct('}') => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
            }
            i = j + 1;
        } else {
            out.push(tokens[i].clone());
            i += 1;
        }
    }
    out
}
