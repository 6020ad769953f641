//! The architecture invariants of ARCHITECTURE.md, checked over the source tree: the CLI
//! is the top floor, the library's modules import each other without a circle, only the
//! CLI reads configuration from the environment, and no function outgrows a glance.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest a function may be, in lines from its signature to its closing brace.
const MAX_FUNCTION_LINES: usize = 60;

/// The Rust source trees whose functions are measured.
const MEASURED: [&str; 5] = [
    "src",
    "agents/src",
    "channel/src",
    "bridge/src",
    "python/src",
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// A line without its comment and with its string and char literals emptied, so braces
/// and paths are only counted in code.
fn code_of(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => break,
            '"' => {
                out.push('"');
                while let Some(d) = chars.next() {
                    match d {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
                out.push('"');
            }
            '\'' => {
                // A char literal ('x', '\n', '{'), not a lifetime ('a).
                let rest: String = chars.clone().take(3).collect();
                let literal = rest.starts_with('\\') || rest.chars().nth(1) == Some('\'');
                if literal {
                    while let Some(d) = chars.next() {
                        if d == '\\' {
                            chars.next();
                        } else if d == '\'' {
                            break;
                        }
                    }
                }
                out.push('\'');
            }
            _ => out.push(c),
        }
    }
    out
}

/// The code lines of a file (raw strings spanning lines are rare enough in this tree to
/// be ignored).
fn code_lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(code_of)
        .collect()
}

/// Functions longer than the limit in `file`: (first line, name, length).
fn long_functions(file: &Path) -> Vec<(usize, String, usize)> {
    let lines = code_lines(file);
    let mut out = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let Some(name) = function_name(line) else {
            continue;
        };
        if let Some(length) = body_length(&lines[start..])
            && length > MAX_FUNCTION_LINES
        {
            out.push((start + 1, name, length));
        }
    }
    out
}

/// The name of the function a line declares, if it declares one.
fn function_name(line: &str) -> Option<String> {
    // Not split at '(': `pub(crate)` and `pub(super)` must stay whole words to be known.
    let words: Vec<&str> = line
        .split(|c: char| c.is_whitespace() || c == '<')
        .filter(|w| !w.is_empty())
        .collect();
    let at = words.iter().position(|w| *w == "fn")?;
    let before_ok = words[..at].iter().all(|w| {
        matches!(
            *w,
            "pub" | "pub(crate)" | "pub(super)" | "const" | "async" | "unsafe" | "extern"
        ) || w.starts_with("pub(")
            || w.starts_with('"')
    });
    let name = words.get(at + 1)?.split('(').next()?;
    (before_ok && !name.is_empty()).then(|| name.to_string())
}

/// Lines from a declaration to its body's closing brace; `None` for a declaration
/// without a body (a trait method).
fn body_length(lines: &[String]) -> Option<usize> {
    let mut depth = 0i64;
    let mut opened = false;
    for (n, line) in lines.iter().enumerate() {
        if !opened && line.contains(';') && !line.contains('{') {
            return None;
        }
        for c in line.chars() {
            match c {
                '{' => {
                    depth += 1;
                    opened = true;
                }
                '}' => depth -= 1,
                _ => {}
            }
        }
        if opened && depth == 0 {
            return Some(n + 1);
        }
    }
    None
}

#[test]
fn no_function_is_longer_than_sixty_lines() {
    let mut long = Vec::new();
    for tree in MEASURED {
        for file in rust_files(&root().join(tree)) {
            for (line, name, length) in long_functions(&file) {
                let file = file.strip_prefix(root()).unwrap().display().to_string();
                long.push(format!("{file}:{line} {name} ({length} lines)"));
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The top-level module of the skylane crate a file of `src/` belongs to.
fn module_of(file: &Path) -> Option<String> {
    let relative = file.strip_prefix(root().join("src")).ok()?;
    let first = relative.components().next()?.as_os_str().to_str()?;
    let module = first.strip_suffix(".rs").unwrap_or(first);
    (!matches!(module, "lib" | "main")).then(|| module.to_string())
}

/// Which top-level modules each module's code names (`crate::other`).
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in rust_files(&root().join("src")) {
        let Some(module) = module_of(&file) else {
            continue;
        };
        let named = graph.entry(module.clone()).or_default();
        for line in code_lines(&file) {
            for (at, _) in line.match_indices("crate::") {
                let other: String = line[at + 7..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if other != module && !other.is_empty() {
                    named.insert(other);
                }
            }
        }
    }
    graph
}

/// A circle in the graph, as the modules on it, if there is one.
fn find_circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        module: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|m| m == module) {
            let mut circle = path[at..].to_vec();
            circle.push(module.to_string());
            return Some(circle);
        }
        if !done.insert(module.to_string()) {
            return None;
        }
        path.push(module.to_string());
        for next in graph.get(module).into_iter().flatten() {
            if let Some(circle) = visit(next, graph, path, done) {
                return Some(circle);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|module| visit(module, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_library_modules_import_each_other_without_a_circle() {
    let graph = module_graph();
    assert!(
        graph.contains_key("sim") && graph.contains_key("trace"),
        "{graph:?}"
    );
    if let Some(circle) = find_circle(&graph) {
        panic!("import circle: {}", circle.join(" -> "));
    }
    // The seams named in ARCHITECTURE.md, one way only.
    for (lower, upper) in [
        ("sim", "trace"),
        ("scenario", "policies"),
        ("inputs", "scenario"),
        ("sim", "session"),
    ] {
        assert!(
            !graph[lower].contains(upper),
            "{lower} names {upper}, which sits above it"
        );
    }
}

#[test]
fn a_circle_is_found_when_there_is_one() {
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a"]),
        ("d", vec![]),
    ]
    .into_iter()
    .map(|(m, to)| (m.to_string(), to.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(find_circle(&graph).unwrap(), ["a", "b", "c", "a"]);
}

#[test]
fn functions_of_every_visibility_are_measured() {
    for (line, name) in [
        ("fn plain(x: u8) -> u8 {", "plain"),
        ("    pub fn public<T>(t: T) {", "public"),
        ("    pub(crate) fn in_the_crate() {", "in_the_crate"),
        (
            "pub(super) async fn in_the_parent(&self) {",
            "in_the_parent",
        ),
        ("pub(crate) const unsafe fn all_at_once() {", "all_at_once"),
        ("pub extern \"C\" fn exported() {", "exported"),
    ] {
        assert_eq!(
            function_name(&code_of(line)).as_deref(),
            Some(name),
            "{line}"
        );
    }
    for line in [
        "let f: fn(u8) -> u8 = g;",
        "impl Fn(u8) for X {",
        "// fn commented() {",
    ] {
        assert_eq!(function_name(&code_of(line)), None, "{line}");
    }
}

/// Files outside `allowed` whose code contains `needle`, for the trees given.
fn code_naming(needle: &str, trees: &[&str], allowed: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for tree in trees {
        for file in rust_files(&root().join(tree)) {
            let relative = file.strip_prefix(root()).unwrap().display().to_string();
            if allowed.iter().any(|a| relative.starts_with(a)) {
                continue;
            }
            if code_lines(&file).iter().any(|line| line.contains(needle)) {
                found.push(relative);
            }
        }
    }
    found
}

#[test]
fn only_the_command_line_names_the_cli_module() {
    let allowed = ["src/cli/", "src/main.rs"];
    for needle in ["crate::cli", "skylane::cli", "super::cli"] {
        let found = code_naming(needle, &["src", "python/src", "examples"], &allowed);
        assert!(found.is_empty(), "{needle} outside the CLI: {found:?}");
    }
}

#[test]
fn only_the_command_line_reads_configuration_from_the_environment() {
    // The bridge reads DISPLAY (whether sumo-gui can open) and SKYLANE_VENV (where the
    // embedded interpreter's packages are): facts of the machine, not configuration.
    let allowed = ["src/cli/", "src/main.rs", "bridge/src/"];
    let trees = [
        "src",
        "agents/src",
        "channel/src",
        "bridge/src",
        "python/src",
    ];
    for needle in ["env::var(", "env::var_os(", "env::vars("] {
        let found = code_naming(needle, &trees, &allowed);
        assert!(found.is_empty(), "{needle} outside the CLI: {found:?}");
    }
}
