//! The architecture invariants of `ARCHITECTURE.md` that the source text
//! can show, checked without tools.
//!
//! Every file under `src/` is read, as two crates: the library (`lib.rs`
//! and its modules) and the binary (`main.rs` and `cli/`, whose `crate` is
//! the binary and which reach the library as `muplc::…`, a path into
//! another crate that neither test follows); comments, string and
//! character literals and `#[cfg(test)]` items are blanked out, and files
//! declared by a `#[cfg(test)] mod x;` are left out (test code may reach
//! anywhere). What remains is searched for `use` declarations and for
//! `crate::…`, `super::…` and `self::…` paths, and each path is resolved to
//! the file that defines what it names, following `use` re-exports (so
//! `super::AntiWindupController`, re-exported by `antiwindup/mod.rs`, is a
//! dependency on `antiwindup/modified.rs`).
//!
//! - **No circle**: within each module, its child files and folders (a
//!   folder counts as one, with everything below it) must not depend on
//!   each other round a circle. The module's own root file (`mod.rs`,
//!   `lib.rs`, or `x.rs` for the folder `x/`) is not counted: it declares
//!   the children and re-exports their items, so every child depends on it
//!   and it on them. [`KNOWN_CIRCLES`] lists the circles that are known and
//!   being removed elsewhere; the test fails if one of them has gone, so
//!   that the list only shrinks.
//! - **Layering**: the dependencies that [`FORBIDDEN`] rules out.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A module path below the crate root (`["antiwindup", "modified"]`).
type Module = Vec<String>;

/// The paths of one `use` declaration, each with the name it binds (`None`
/// for a glob).
type UsePaths = Vec<(Vec<String>, Option<String>)>;

/// `(from, to, why)`: no file in or below the module `from` may depend on
/// one in or below `to`.
const FORBIDDEN: &[(&str, &str, &str)] = &[
    ("linalg", "lti", "linalg knows no control systems"),
    ("linalg", "ident", "linalg knows no control systems"),
    ("linalg", "synth", "linalg knows no control systems"),
    ("linalg", "plant", "linalg knows no control systems"),
    ("linalg", "codegen", "linalg knows no control systems"),
    ("lti", "ident", "lti knows nothing of identification"),
    ("lti", "synth", "lti is below synthesis"),
    ("lti", "plant", "lti knows nothing of hydraulics"),
    ("lti", "codegen", "lti knows nothing of PLCs"),
    ("lti", "st", "lti knows nothing of PLCs"),
    ("ident", "plant", "identification takes data only"),
    ("st", "synth", "st knows no synthesis"),
    ("st", "ident", "st knows no identification"),
    ("st", "plant", "st knows no hydraulics"),
    (
        "codegen",
        "plant",
        "codegen takes a controller and knows no hydraulics; closed loops are verify's",
    ),
    (
        "codegen",
        "st",
        "codegen writes ST and does not run it; the interpreter runs are verify's",
    ),
    (
        "codegen",
        "verify",
        "verification sits above what it verifies",
    ),
];

/// Circles that exist today (module, its members sorted), each still to
/// be broken. None are left (issue 18); a circle that must stay for a
/// while is listed here with why, and the test fails when it goes.
const KNOWN_CIRCLES: &[(&str, &[&str])] = &[];

/// One source file, its code blanked as the module docs say.
struct SourceFile {
    /// Relative to the repository, for messages.
    path: String,
    code: String,
    /// The names its `use` declarations bind, each with the absolute path
    /// it stands for.
    imports: BTreeMap<String, Module>,
}

/// A dependency of one file on another, with where it is written.
#[derive(Clone)]
struct Reference {
    from: Module,
    to: Module,
    at: String,
}

fn repository() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// `src/a/mod.rs` → `a`, `src/a/b.rs` → `a::b`, `src/lib.rs` and
/// `src/main.rs` → the root of their crate.
fn module_of(relative: &Path) -> Module {
    let mut parts: Module = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    if last != "mod.rs" && last != "lib.rs" && last != "main.rs" {
        parts.push(last.trim_end_matches(".rs").to_string());
    }
    parts
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// `source` with comments and the contents of string and character literals
/// replaced by spaces (newlines kept, so offsets keep their line).
fn blank_non_code(source: &str) -> String {
    let s = source.as_bytes();
    let mut out = s.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for b in &mut out[from..to.min(s.len())] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    };
    let mut i = 0;
    while i < s.len() {
        let prev_ident = i > 0 && is_ident(s[i - 1]);
        if s[i..].starts_with(b"//") {
            let end = s[i..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(s.len(), |p| i + p);
            blank(&mut out, i, end);
            i = end;
        } else if s[i..].starts_with(b"/*") {
            let mut depth = 0;
            let mut j = i;
            while j < s.len() {
                if s[j..].starts_with(b"/*") {
                    depth += 1;
                    j += 2;
                } else if s[j..].starts_with(b"*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j);
            i = j;
        } else if !prev_ident && (s[i] == b'r' || s[i..].starts_with(b"br")) && {
            let k = if s[i] == b'r' { i + 1 } else { i + 2 };
            let hashes = s[k..].iter().take_while(|&&b| b == b'#').count();
            s.get(k + hashes) == Some(&b'"')
        } {
            let k = if s[i] == b'r' { i + 1 } else { i + 2 };
            let hashes = s[k..].iter().take_while(|&&b| b == b'#').count();
            let body = k + hashes + 1;
            let mut close = b"\"".to_vec();
            close.extend(std::iter::repeat_n(b'#', hashes));
            let end = s[body..]
                .windows(close.len())
                .position(|w| w == close.as_slice())
                .map_or(s.len(), |p| body + p + close.len());
            blank(&mut out, body, end - close.len());
            i = end;
        } else if s[i] == b'"' {
            let mut j = i + 1;
            while j < s.len() && s[j] != b'"' {
                j += if s[j] == b'\\' { 2 } else { 1 };
            }
            blank(&mut out, i + 1, j);
            i = j + 1;
        } else if s[i] == b'\'' {
            // A character literal ('x', '\n', 'é') or a lifetime ('a).
            let j = if s.get(i + 1) == Some(&b'\\') {
                let close = s[i + 2..].iter().position(|&b| b == b'\'');
                close.map(|p| i + 2 + p)
            } else {
                let ch_len = source[i + 1..].chars().next().map_or(1, char::len_utf8);
                (s.get(i + 1 + ch_len) == Some(&b'\'')).then_some(i + 1 + ch_len)
            };
            match j {
                Some(j) => {
                    blank(&mut out, i + 1, j);
                    i = j + 1;
                }
                None => i += 1,
            }
        } else {
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The end (exclusive) of the bracketed group that opens at `open`.
fn matching_close(s: &[u8], open: usize) -> usize {
    let mut depth = 0usize;
    for (k, &b) in s.iter().enumerate().skip(open) {
        match b {
            b'{' | b'(' | b'[' => depth += 1,
            b'}' | b')' | b']' => {
                depth -= 1;
                if depth == 0 {
                    return k + 1;
                }
            }
            _ => {}
        }
    }
    s.len()
}

fn skip_space(s: &[u8], mut i: usize) -> usize {
    while i < s.len() && s[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// Blanks every `#[cfg(test)]` item of `code`; the names of the modules
/// declared by `#[cfg(test)] mod name;` (files of test code).
fn remove_test_items(code: &mut String) -> Vec<String> {
    let mut test_modules = Vec::new();
    let mut bytes = std::mem::take(code).into_bytes();
    let mut from = 0;
    while let Some(p) = find(&bytes, from, b"#[cfg(test)]") {
        let mut i = skip_space(&bytes, p + b"#[cfg(test)]".len());
        while bytes.get(i) == Some(&b'#') {
            i = skip_space(&bytes, matching_close(&bytes, i + 1));
        }
        let item = i;
        let text = String::from_utf8_lossy(&bytes[item..]).into_owned();
        let words: Vec<&str> = text
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .filter(|w| !w.is_empty())
            .take(4)
            .collect();
        let is_use = words.iter().take_while(|w| **w != "use").count() < words.len()
            && words
                .iter()
                .take_while(|w| **w != "use")
                .all(|w| matches!(*w, "pub" | "crate" | "super" | "in"));
        let semicolon = bytes[item..].iter().position(|&b| b == b';');
        let brace = bytes[item..].iter().position(|&b| b == b'{');
        let end = match (semicolon, brace) {
            (Some(sc), Some(br)) if br < sc && !is_use => matching_close(&bytes, item + br),
            (None, Some(br)) => matching_close(&bytes, item + br),
            (Some(sc), _) => {
                if let Some(m) = words.iter().position(|w| *w == "mod")
                    && let Some(name) = words.get(m + 1)
                {
                    test_modules.push((*name).to_string());
                }
                item + sc + 1
            }
            (None, None) => bytes.len(),
        };
        for b in &mut bytes[p..end] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
        from = end;
    }
    *code = String::from_utf8_lossy(&bytes).into_owned();
    test_modules
}

fn find(hay: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    hay.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| from + p)
}

fn line_of(code: &str, offset: usize) -> usize {
    code[..offset].bytes().filter(|&b| b == b'\n').count() + 1
}

/// The paths a `use` tree stands for, each with the name it binds (`None`
/// for a glob).
fn expand_use_tree(prefix: &[String], tree: &str, out: &mut UsePaths) {
    let tree = tree.trim();
    if tree.is_empty() {
        return;
    }
    let mut path = prefix.to_vec();
    let mut rest = tree;
    loop {
        rest = rest.trim_start_matches("::").trim();
        if let Some(inner) = rest.strip_prefix('{') {
            let inner = inner.strip_suffix('}').unwrap_or(inner);
            for part in split_top_level(inner) {
                expand_use_tree(&path, part, out);
            }
            return;
        }
        let end = rest.find("::").unwrap_or(rest.len());
        let segment = rest[..end].trim();
        rest = &rest[end..];
        if rest.is_empty() {
            if segment == "*" {
                out.push((path, None));
            } else if segment == "self" {
                let name = path.last().cloned();
                out.push((path, name));
            } else {
                let (name, alias) = match segment.split_once(" as ") {
                    Some((n, a)) => (n.trim(), a.trim()),
                    None => (segment, segment),
                };
                path.push(name.to_string());
                out.push((path, (alias != "_").then(|| alias.to_string())));
            }
            return;
        }
        path.push(segment.to_string());
    }
}

fn split_top_level(s: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let mut depth = 0;
    let mut start = 0;
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

/// The `use` declarations of `code`: (offset, paths with the names bound).
fn use_declarations(code: &str) -> Vec<(usize, UsePaths)> {
    let s = code.as_bytes();
    let mut found = Vec::new();
    let mut from = 0;
    while let Some(p) = find(s, from, b"use") {
        from = p + 3;
        let before_ok = p == 0 || !(is_ident(s[p - 1]) || s[p - 1] == b':');
        let after_ok = s.get(p + 3).is_some_and(u8::is_ascii_whitespace);
        if !(before_ok && after_ok) {
            continue;
        }
        let Some(end) = s[p..].iter().position(|&b| b == b';') else {
            break;
        };
        let tree: String = code[p + 3..p + end]
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
            .replace(":: ", "::")
            .replace(" ::", "::");
        let mut paths = Vec::new();
        expand_use_tree(&[], &tree, &mut paths);
        found.push((p, paths));
        from = p + end;
    }
    found
}

/// The `crate::…`, `super::…` and `self::…` paths written in `code`
/// (offset, segments).
fn inline_paths(code: &str) -> Vec<(usize, Vec<String>)> {
    let s = code.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let starts = [&b"crate::"[..], b"super::", b"self::"]
            .iter()
            .any(|k| s[i..].starts_with(k));
        let before_ok = i == 0 || !(is_ident(s[i - 1]) || s[i - 1] == b':');
        if !(starts && before_ok) {
            i += 1;
            continue;
        }
        let begin = i;
        let mut segments = Vec::new();
        loop {
            let start = i;
            while i < s.len() && is_ident(s[i]) {
                i += 1;
            }
            if i == start {
                break;
            }
            segments.push(code[start..i].to_string());
            if s[i..].starts_with(b"::") && s.get(i + 2).is_some_and(|&b| is_ident(b)) {
                i += 2;
            } else {
                break;
            }
        }
        found.push((begin, segments));
        i = i.max(begin + 1);
    }
    found
}

struct Crate {
    files: BTreeMap<Module, SourceFile>,
}

/// The two crates whose sources share `src/`.
#[derive(Clone, Copy, PartialEq)]
enum Target {
    /// `lib.rs` and everything but the binary's files.
    Library,
    /// `main.rs` and `cli/`.
    Binary,
}

impl Target {
    fn owns(self, relative: &Path) -> bool {
        let binary = relative == Path::new("main.rs") || relative.starts_with("cli");
        binary == (self == Target::Binary)
    }
}

impl Crate {
    fn read(target: Target) -> Crate {
        let src = repository().join("src");
        let mut paths = Vec::new();
        rust_files(&src, &mut paths);
        let mut files = BTreeMap::new();
        let mut test_only: BTreeSet<Module> = BTreeSet::new();
        for path in paths {
            let relative = path.strip_prefix(&src).expect("below src");
            if !target.owns(relative) {
                continue;
            }
            let module = module_of(relative);
            let source = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let mut code = blank_non_code(&source);
            for name in remove_test_items(&mut code) {
                let mut m = module.clone();
                m.push(name);
                test_only.insert(m);
            }
            files.insert(
                module,
                SourceFile {
                    path: format!("src/{}", relative.display()),
                    code,
                    imports: BTreeMap::new(),
                },
            );
        }
        files.retain(|m, _| !test_only.iter().any(|t| m.starts_with(t)));
        let mut krate = Crate { files };
        let modules: Vec<Module> = krate.files.keys().cloned().collect();
        for module in modules {
            let mut imports = BTreeMap::new();
            for (_, paths) in use_declarations(&krate.files[&module].code) {
                for (path, name) in paths {
                    if let (Some(name), Some(absolute)) = (name, krate.absolute(&module, &path)) {
                        imports.insert(name, absolute);
                    }
                }
            }
            if let Some(file) = krate.files.get_mut(&module) {
                file.imports = imports;
            }
        }
        krate
    }

    /// `path` as written in the file of `module`, from the crate root;
    /// `None` for a path into another crate.
    fn absolute(&self, module: &[String], path: &[String]) -> Option<Module> {
        let (first, rest) = path.split_first()?;
        let mut base: Module = match first.as_str() {
            "crate" => Vec::new(),
            "self" => module.to_vec(),
            "super" => {
                let mut base = module.to_vec();
                base.pop()?;
                let mut rest = rest;
                while let Some(("super", more)) =
                    rest.split_first().map(|(s, more)| (s.as_str(), more))
                {
                    base.pop()?;
                    rest = more;
                }
                base.extend(rest.iter().cloned());
                return Some(base);
            }
            // A child module named without `self::` (2018 paths).
            child => {
                let mut m = module.to_vec();
                m.push(child.to_string());
                if !self.files.contains_key(&m) {
                    return None;
                }
                m.truncate(module.len());
                m.push(first.clone());
                m.extend(rest.iter().cloned());
                return Some(m);
            }
        };
        base.extend(rest.iter().cloned());
        Some(base)
    }

    /// The file that defines what the absolute `path` names.
    fn resolve(&self, path: &[String], depth: usize) -> Module {
        let mut k = path.len();
        while k > 0 && !self.files.contains_key(&path[..k]) {
            k -= 1;
        }
        let module = path[..k].to_vec();
        if let (Some(name), Some(file)) = (path.get(k), self.files.get(&module))
            && let Some(target) = file.imports.get(name)
            && depth < 16
            && target.as_slice() != path
        {
            let mut next = target.clone();
            next.extend(path[k + 1..].iter().cloned());
            return self.resolve(&next, depth + 1);
        }
        module
    }

    /// Every dependency of one file on another.
    fn references(&self) -> Vec<Reference> {
        let mut out = Vec::new();
        for (module, file) in &self.files {
            let mut paths: Vec<(usize, Vec<String>)> = inline_paths(&file.code);
            for (offset, used) in use_declarations(&file.code) {
                paths.extend(used.into_iter().map(|(p, _)| (offset, p)));
            }
            for (offset, path) in paths {
                let Some(absolute) = self.absolute(module, &path) else {
                    continue;
                };
                let to = self.resolve(&absolute, 0);
                if &to != module {
                    out.push(Reference {
                        from: module.clone(),
                        to,
                        at: format!(
                            "{}:{} ({})",
                            file.path,
                            line_of(&file.code, offset),
                            path.join("::")
                        ),
                    });
                }
            }
        }
        out
    }
}

/// The edges between the children of each module: (module, from child, to
/// child) with the first reference that makes each.
fn sibling_edges(references: &[Reference]) -> BTreeMap<(Module, String, String), String> {
    let mut edges = BTreeMap::new();
    for r in references {
        let common = r.from.iter().zip(&r.to).take_while(|(a, b)| a == b).count();
        if let (Some(from), Some(to)) = (r.from.get(common), r.to.get(common)) {
            edges
                .entry((r.from[..common].to_vec(), from.clone(), to.clone()))
                .or_insert_with(|| r.at.clone());
        }
    }
    edges
}

/// The circles (strongly connected sets of two or more children) of each
/// module, members sorted.
fn circles(edges: &BTreeMap<(Module, String, String), String>) -> BTreeSet<(Module, Vec<String>)> {
    let mut graphs: BTreeMap<&Module, BTreeMap<&String, BTreeSet<&String>>> = BTreeMap::new();
    for (module, from, to) in edges.keys() {
        graphs
            .entry(module)
            .or_default()
            .entry(from)
            .or_default()
            .insert(to);
    }
    let mut found = BTreeSet::new();
    for (module, graph) in graphs {
        let reach = |start: &String| {
            let mut seen: BTreeSet<&String> = BTreeSet::new();
            let mut stack = vec![start];
            while let Some(n) = stack.pop() {
                for next in graph.get(n).into_iter().flatten() {
                    if seen.insert(next) {
                        stack.push(next);
                    }
                }
            }
            seen
        };
        let reachable: BTreeMap<&String, BTreeSet<&String>> =
            graph.keys().map(|n| (*n, reach(n))).collect();
        for (node, from_node) in &reachable {
            if !from_node.contains(node) {
                continue;
            }
            let members: Vec<String> = from_node
                .iter()
                .filter(|m| reachable.get(*m).is_some_and(|r| r.contains(node)))
                .map(|m| (*m).clone())
                .collect();
            found.insert((module.clone(), members));
        }
    }
    found
}

fn module_name(m: &[String]) -> String {
    if m.is_empty() {
        "the crate root".to_string()
    } else {
        m.join("::")
    }
}

#[test]
fn no_import_circle_among_the_files_of_a_module() {
    let library = Crate::read(Target::Library);
    let binary = Crate::read(Target::Binary);
    // The binary's files sit below `cli`: its circles are named by that
    // module and cannot be mistaken for the library's.
    assert!(
        binary.files.keys().all(|m| m.is_empty() || m[0] == "cli"),
        "the binary has files outside src/cli/"
    );
    assert!(
        binary.files.len() > 5,
        "the binary's subcommand files are read"
    );
    let mut edges = sibling_edges(&library.references());
    edges.extend(sibling_edges(&binary.references()));
    let found = circles(&edges);
    let known: BTreeSet<(Module, Vec<String>)> = KNOWN_CIRCLES
        .iter()
        .map(|(m, members)| {
            let module = m.split("::").filter(|s| !s.is_empty()).map(String::from);
            (
                module.collect(),
                members.iter().map(|s| (*s).to_string()).collect(),
            )
        })
        .collect();
    let mut message = String::new();
    for (module, members) in found.difference(&known) {
        let _ = writeln!(
            message,
            "circle in {}: {}",
            module_name(module),
            members.join(", ")
        );
        for ((m, from, to), at) in &edges {
            if m == module && members.contains(from) && members.contains(to) {
                let _ = writeln!(message, "  {from} → {to}: {at}");
            }
        }
    }
    for (module, members) in known.difference(&found) {
        let _ = writeln!(
            message,
            "the known circle in {} ({}) is gone: remove it from KNOWN_CIRCLES",
            module_name(module),
            members.join(", ")
        );
    }
    assert!(message.is_empty(), "{message}");
}

#[test]
fn layers_depend_only_downwards() {
    let krate = Crate::read(Target::Library);
    for (from, to, _) in FORBIDDEN {
        for m in [from, to] {
            assert!(
                krate.files.contains_key(&vec![(*m).to_string()]),
                "FORBIDDEN names `{m}`, which is not a module of src/"
            );
        }
    }
    let mut message = String::new();
    for r in krate.references() {
        for (from, to, why) in FORBIDDEN {
            if r.from.first().map(String::as_str) == Some(from)
                && r.to.first().map(String::as_str) == Some(to)
            {
                let _ = writeln!(message, "{from} → {to} ({why}): {}", r.at);
            }
        }
    }
    assert!(message.is_empty(), "{message}");
}

/// The reader itself, on text whose dependencies are known: it must see
/// `use` trees, inline paths and re-exports, and skip comments, strings
/// and test items, or the two tests above could pass by seeing nothing.
#[test]
fn the_reader_finds_what_is_written_and_only_that() {
    let code = blank_non_code(
        "use super::{a::{self, B}, c::D as E};\n\
         // use crate::hidden;\n\
         let s = \"crate::in_a_string\"; let r = r#\"super::raw\"#; let c = '\"';\n\
         fn f<'a>(x: &'a crate::f::G) -> crate::h::I { super::j::k() }\n\
         #[cfg(test)]\nmod tests { use crate::only_in_tests; }\n\
         #[cfg(test)]\nmod more_tests;\n",
    );
    let mut code = code;
    let test_modules = remove_test_items(&mut code);
    assert_eq!(test_modules, vec!["more_tests".to_string()]);
    let uses: Vec<(Vec<String>, Option<String>)> = use_declarations(&code)
        .into_iter()
        .flat_map(|(_, p)| p)
        .collect();
    let words = |p: &[&str]| p.iter().map(|s| (*s).to_string()).collect::<Vec<_>>();
    assert_eq!(
        uses,
        vec![
            (words(&["super", "a"]), Some("a".to_string())),
            (words(&["super", "a", "B"]), Some("B".to_string())),
            (words(&["super", "c", "D"]), Some("E".to_string())),
        ]
    );
    let inline: Vec<Vec<String>> = inline_paths(&code).into_iter().map(|(_, p)| p).collect();
    assert_eq!(
        inline,
        vec![
            words(&["super"]),
            words(&["crate", "f", "G"]),
            words(&["crate", "h", "I"]),
            words(&["super", "j", "k"]),
        ]
    );

    // The binary is read as its own crate: its subcommands' references to
    // the shared helpers are seen, and nothing of the library is in it.
    let binary = Crate::read(Target::Binary);
    assert!(
        binary
            .references()
            .iter()
            .any(|r| r.from == words(&["cli", "run"]) && r.to == words(&["cli", "common"])),
        "cli/run.rs → cli/common.rs is not seen"
    );
    assert!(!binary.files.contains_key(&words(&["pipeline"])));

    let krate = Crate::read(Target::Library);
    assert!(!krate.files.contains_key(&words(&["cli"])));
    // A re-export is followed to the file that defines the item.
    let decomposition = vec!["antiwindup".to_string(), "decomposition".to_string()];
    let path = krate
        .absolute(&decomposition, &words(&["super", "AntiWindupError"]))
        .expect("a path in this crate");
    assert_eq!(krate.resolve(&path, 0), vec!["antiwindup".to_string()]);
    let reexported = krate
        .absolute(&decomposition, &words(&["super", "AntiWindupController"]))
        .expect("a path in this crate");
    assert_eq!(
        krate.resolve(&reexported, 0),
        words(&["antiwindup", "modified"])
    );
    // Test-only files are not read; the circle finder finds a circle.
    assert!(!krate.files.contains_key(&words(&["st", "tests"])));
    let mut edges = BTreeMap::new();
    for (from, to) in [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")] {
        edges.insert(
            (Vec::new(), from.to_string(), to.to_string()),
            String::new(),
        );
    }
    let expected: BTreeSet<(Module, Vec<String>)> = [(Vec::new(), words(&["a", "b", "c"]))]
        .into_iter()
        .collect();
    assert_eq!(circles(&edges), expected);
}

/// Lines a source file may have: the issue's "about 1,200", with a margin
/// so that a file near the mark is not failed for one more doc line.
const MAX_SOURCE_LINES: usize = 1_250;

#[test]
fn no_source_file_is_much_longer_than_1200_lines() {
    let src = repository().join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    let mut message = String::new();
    let mut longest = (0, String::new());
    for path in paths {
        let relative = path.strip_prefix(&src).expect("below src");
        // Test files are exempt: a table of cases is read one at a time.
        let is_test = relative.file_name().is_some_and(|n| n == "tests.rs")
            || relative.iter().any(|part| part == "tests");
        if is_test {
            continue;
        }
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let lines = text.lines().count();
        if lines > longest.0 {
            longest = (lines, relative.display().to_string());
        }
        if lines > MAX_SOURCE_LINES {
            let _ = writeln!(
                message,
                "src/{}: {lines} lines (split it by concern)",
                relative.display()
            );
        }
    }
    assert!(longest.0 > 500, "the files are read: longest {longest:?}");
    assert!(message.is_empty(), "{message}");
}
