//! The architecture, checked from the source so that it cannot go stale: no cycle between the
//! top-level modules of `src/`, a pure core (no wall clock, tokio, sockets, global RNG or
//! `HashMap` outside the shell), and ARCHITECTURE.md showing the current module graph.
//!
//! Only comment-free, string-free code counts: a doc link such as [`crate::protocol`] in a
//! `//!` line is not a dependency. Dependencies are the `crate::X` (and, from the binary,
//! `hexpilot::X`) paths; `super::` paths are not followed, so reach other top-level modules
//! through `crate::`. Regenerate the graph in ARCHITECTURE.md with
//! `HEXPILOT_BLESS=1 cargo test --release --test it architecture::`.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// The thin shell: the only files that may read the wall clock, own sockets or use tokio. An
/// entry ending in `/` covers a directory; everything else in `src/` is the pure core.
const SHELL: &[&str] = &["src/runtime/", "src/runtime.rs", "src/cli/", "src/main.rs"];

/// What the pure core must not mention, and why.
const FORBIDDEN_IN_CORE: &[(&str, &str)] = &[
    ("Instant::now", "reads the wall clock"),
    ("std::time::Instant", "the wall clock"),
    ("SystemTime", "the wall clock"),
    ("tokio", "the async runtime"),
    ("std::net", "sockets"),
    ("thread_rng", "a global RNG"),
    ("HashMap<", "hash-ordered iteration"),
];

const BLESS_COMMAND: &str = "HEXPILOT_BLESS=1 cargo test --release --test it architecture::";
const GRAPH_BEGIN: &str = "<!-- module-graph:begin -->";
const GRAPH_END: &str = "<!-- module-graph:end -->";

// ---------------------------------------------------------------------------------------------
// Source reading

/// Every `src/**/*.rs` as (path relative to the repo root with `/` separators, text), sorted.
fn source_files() -> Vec<(String, String)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let entries =
            std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "rs") {
                out.push(path);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    walk(&root.join("src"), &mut paths);
    let mut files: Vec<(String, String)> = paths
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(root).expect("under the repo root");
            let rel = rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>();
            let text = std::fs::read_to_string(p)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()));
            (rel.join("/"), text)
        })
        .collect();
    files.sort();
    files
}

/// The top-level module a file belongs to (`src/X.rs` or `src/X/…` → `X`); `None` for the
/// crate roots `src/lib.rs` and `src/main.rs`.
fn top_module(rel: &str) -> Option<String> {
    let rest = rel.strip_prefix("src/")?;
    if rest == "lib.rs" || rest == "main.rs" {
        return None;
    }
    let first = rest.split('/').next()?;
    Some(first.strip_suffix(".rs").unwrap_or(first).to_string())
}

fn is_shell(rel: &str) -> bool {
    SHELL.iter().any(|s| if s.ends_with('/') { rel.starts_with(s) } else { rel == *s })
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The code with comments (`//`, `///`, `//!`, nested `/* */`), string literals (plain, byte,
/// raw) and char literals blanked out; newlines stay, so line numbers do not move.
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let blank = |ch: char, out: &mut String| out.push(if ch == '\n' { '\n' } else { ' ' });
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        let prev = if i > 0 { Some(c[i - 1]) } else { None };
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    blank(c[i], &mut out);
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && !prev.is_some_and(|p| is_ident_char(p) && p != 'b')
            && matches!(next, Some('"') | Some('#'))
            && raw_string_hashes(&c, i + 1).is_some()
        {
            let hashes = raw_string_hashes(&c, i + 1).unwrap_or(0);
            out.push('r');
            i += 1 + hashes + 1; // r, #…, opening quote
            out.push('"');
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
                    i += 1 + hashes;
                    break;
                }
                blank(c[i], &mut out);
                i += 1;
            }
            out.push('"');
        } else if c[i] == '"' {
            out.push('"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    blank(c[i], &mut out);
                    i += 1;
                }
                if i < c.len() {
                    blank(c[i], &mut out);
                    i += 1;
                }
            }
            out.push('"');
            i += 1;
        } else if c[i] == '\'' && next == Some('\\') {
            // Escaped char literal: '\n', '\'', '\u{1F600}'.
            out.push_str("' ");
            i += 3;
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            out.push('\'');
            i += 1;
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            // One-char literal such as '"'; anything else after a quote is a lifetime or label.
            out.push_str("' '");
            i += 3;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The number of `#` of a raw string whose `#`s or quote start at `at`, if one starts there.
fn raw_string_hashes(c: &[char], at: usize) -> Option<usize> {
    let hashes = c[at..].iter().take_while(|&&ch| ch == '#').count();
    (c.get(at + hashes) == Some(&'"')).then_some(hashes)
}

/// The top-level names each line's code reaches through `crate::` or `hexpilot::` (the library
/// seen from the binary), with 1-based line numbers. `use crate::{a::X, b}` yields `a` and `b`.
fn references(code: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (n, line) in code.lines().enumerate() {
        for prefix in ["crate::", "hexpilot::"] {
            let mut from = 0;
            while let Some(pos) = line[from..].find(prefix) {
                let start = from + pos;
                from = start + prefix.len();
                if line[..start].chars().next_back().is_some_and(is_ident_char) {
                    continue;
                }
                let rest = line[from..].trim_start();
                if let Some(group) = rest.strip_prefix('{') {
                    out.extend(group_heads(group).into_iter().map(|m| (n + 1, m)));
                } else {
                    let name: String = rest.chars().take_while(|&ch| is_ident_char(ch)).collect();
                    if !name.is_empty() {
                        out.push((n + 1, name));
                    }
                }
            }
        }
    }
    out
}

/// The first path segment of each element of a `{a::X, b, c::{Y, Z}}` group (after its `{`).
fn group_heads(group: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut at_element_start = true;
    for (i, ch) in group.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => at_element_start = true,
            ch if ch.is_whitespace() => {}
            _ if at_element_start && depth == 0 => {
                at_element_start = false;
                let name: String = group[i..].chars().take_while(|&c| is_ident_char(c)).collect();
                if !name.is_empty() {
                    heads.push(name);
                }
            }
            _ => {}
        }
    }
    heads
}

// ---------------------------------------------------------------------------------------------
// The graph

/// Top-level modules and the dependencies between them, each with the first place that shows it.
#[derive(Debug, Default)]
struct Graph {
    modules: BTreeSet<String>,
    /// from → to → "src/file.rs:line" of the first reference.
    edges: BTreeMap<String, BTreeMap<String, String>>,
}

impl Graph {
    fn deps(&self, m: &str) -> impl Iterator<Item = &String> {
        self.edges.get(m).into_iter().flat_map(|d| d.keys())
    }

    fn evidence(&self, from: &str, to: &str) -> &str {
        self.edges.get(from).and_then(|d| d.get(to)).map_or("?", String::as_str)
    }
}

fn build_graph(files: &[(String, String)]) -> Graph {
    let mut g = Graph {
        modules: files.iter().filter_map(|(p, _)| top_module(p)).collect(),
        ..Default::default()
    };
    for (path, text) in files {
        let Some(from) = top_module(path) else { continue };
        for (line, to) in references(&code_only(text)) {
            if to != from && g.modules.contains(&to) {
                g.edges
                    .entry(from.clone())
                    .or_default()
                    .entry(to)
                    .or_insert(format!("{path}:{line}"));
            }
        }
    }
    g
}

/// A group of modules that all reach each other, and one concrete cycle through it.
#[derive(Debug, PartialEq)]
struct Cycle {
    /// Every module of the group, sorted.
    members: Vec<String>,
    /// The shortest cycle from the group's first module back to it (first = last).
    path: Vec<String>,
}

/// One [`Cycle`] per strongly connected group of modules, sorted; empty when the graph is a DAG.
fn find_cycles(g: &Graph) -> Vec<Cycle> {
    let reach: BTreeMap<&String, BTreeSet<&String>> = g
        .modules
        .iter()
        .map(|m| {
            let mut seen = BTreeSet::new();
            let mut stack: Vec<&String> = g.deps(m).collect();
            while let Some(n) = stack.pop() {
                if seen.insert(n) {
                    stack.extend(g.deps(n));
                }
            }
            (m, seen)
        })
        .collect();
    let mut done = BTreeSet::new();
    let mut cycles = Vec::new();
    for m in &g.modules {
        if done.contains(m) || !reach[m].contains(m) {
            continue;
        }
        let group: BTreeSet<&String> =
            reach[m].iter().copied().filter(|n| reach[*n].contains(m)).collect();
        done.extend(group.iter().copied());
        let path = shortest_cycle(g, m, &group);
        cycles.push(Cycle { members: group.into_iter().cloned().collect(), path });
    }
    cycles
}

/// The shortest path start → … → start inside `group` (breadth first, so it is deterministic).
fn shortest_cycle(g: &Graph, start: &String, group: &BTreeSet<&String>) -> Vec<String> {
    let mut parent: BTreeMap<&String, &String> = BTreeMap::new();
    let mut queue = VecDeque::from([start]);
    while let Some(n) = queue.pop_front() {
        for d in g.deps(n).filter(|d| group.contains(d)) {
            if d == start {
                let mut path = vec![start.clone(), n.clone()];
                let mut at = n;
                while at != start {
                    at = parent[at];
                    path.push(at.clone());
                }
                path.reverse();
                return path;
            }
            if !parent.contains_key(d) {
                parent.insert(d, n);
                queue.push_back(d);
            }
        }
    }
    vec![start.clone(), start.clone()]
}

fn describe_cycle(g: &Graph, cycle: &Cycle) -> String {
    let steps: Vec<String> = cycle
        .path
        .windows(2)
        .map(|w| format!("    {} -> {} ({})", w[0], w[1], g.evidence(&w[0], &w[1])))
        .collect();
    let mut text = format!("cycle {}:\n{}", cycle.path.join(" -> "), steps.join("\n"));
    if cycle.members.len() + 1 > cycle.path.len() {
        text.push_str(&format!("\n    (all of {} reach each other)", cycle.members.join(", ")));
    }
    text
}

/// One line per module, sorted: `module -> dep, dep` (`module -> (none)` for a leaf).
fn render(g: &Graph) -> String {
    g.modules
        .iter()
        .map(|m| {
            let deps: Vec<&str> = g.deps(m).map(String::as_str).collect();
            let deps = if deps.is_empty() { "(none)".to_string() } else { deps.join(", ") };
            format!("{m} -> {deps}\n")
        })
        .collect()
}

/// `file:line: token (why)` for every forbidden token in the core's code.
fn purity_violations(files: &[(String, String)]) -> Vec<String> {
    let mut out = Vec::new();
    for (path, text) in files.iter().filter(|(p, _)| !is_shell(p)) {
        for (n, line) in code_only(text).lines().enumerate() {
            let hits: Vec<&(&str, &str)> =
                FORBIDDEN_IN_CORE.iter().filter(|(token, _)| line.contains(token)).collect();
            if let Some((_, why)) = hits.first() {
                let tokens: Vec<String> = hits.iter().map(|(t, _)| format!("`{t}`")).collect();
                out.push(format!("{path}:{}: {} ({why})", n + 1, tokens.join(", ")));
            }
        }
    }
    out
}

/// ARCHITECTURE.md with the text between the graph markers replaced by `graph`.
fn with_graph(doc: &str, graph: &str) -> Option<String> {
    let begin = doc.find(GRAPH_BEGIN)? + GRAPH_BEGIN.len();
    let end = begin + doc[begin..].find(GRAPH_END)?;
    Some(format!("{}\n```text\n{graph}```\n{}", &doc[..begin], &doc[end..]))
}

// ---------------------------------------------------------------------------------------------
// The checks on this tree

#[test]
fn no_cycle_between_top_level_modules() {
    let g = build_graph(&source_files());
    let cycles = find_cycles(&g);
    let text: Vec<String> = cycles.iter().map(|c| describe_cycle(&g, c)).collect();
    assert!(
        cycles.is_empty(),
        "the top-level modules of src/ depend on each other in a cycle; move the shared piece \
         into a lower module (see ARCHITECTURE.md) so dependencies go one way:\n{}",
        text.join("\n")
    );
}

#[test]
fn pure_core_reads_no_clock_and_owns_no_socket() {
    let bad = purity_violations(&source_files());
    assert!(
        bad.is_empty(),
        "the pure core uses the wall clock, a runtime, a socket, a global RNG or a HashMap; pass \
         SimTime / a seeded RNG in, use BTreeMap, or move the code to the shell ({}):\n{}",
        SHELL.join(", "),
        bad.join("\n")
    );
}

#[test]
fn architecture_md_shows_the_current_module_graph() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_default();
    let graph = render(&build_graph(&source_files()));
    let expected = with_graph(&doc, &graph).unwrap_or_else(|| {
        panic!("ARCHITECTURE.md needs a `{GRAPH_BEGIN}` … `{GRAPH_END}` block for the module graph")
    });
    if std::env::var("HEXPILOT_BLESS").as_deref() == Ok("1") {
        std::fs::write(&path, &expected).expect("write ARCHITECTURE.md");
        return;
    }
    assert!(
        doc == expected,
        "the module graph in ARCHITECTURE.md is out of date with src/; regenerate it with \
         `{BLESS_COMMAND}`. Current graph:\n{graph}"
    );
}

// ---------------------------------------------------------------------------------------------
// The checker itself, on synthetic input

fn files(list: &[(&str, &str)]) -> Vec<(String, String)> {
    list.iter().map(|(p, t)| (p.to_string(), t.to_string())).collect()
}

#[test]
fn finds_a_three_module_cycle_and_names_each_step() {
    let g = build_graph(&files(&[
        ("src/lib.rs", "pub mod a; pub mod b; pub mod c; pub mod d;"),
        ("src/a.rs", "use crate::b::X;"),
        ("src/b/mod.rs", "mod inner;"),
        ("src/b/inner.rs", "\n\nfn f() -> crate::c::Y { todo!() }"),
        ("src/c.rs", "use crate::{a::Z, d};"),
        ("src/d.rs", "pub struct D;"),
    ]));
    let cycles = find_cycles(&g);
    let abc: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    assert_eq!(
        cycles,
        vec![Cycle { members: abc, path: ["a", "b", "c", "a"].map(String::from).to_vec() }]
    );
    let text = describe_cycle(&g, &cycles[0]);
    assert!(text.contains("b -> c (src/b/inner.rs:3)"), "{text}");
    assert!(!text.contains("reach each other"), "{text}");
}

#[test]
fn a_tangle_larger_than_its_shortest_cycle_names_every_member() {
    let g = build_graph(&files(&[
        ("src/a.rs", "use crate::b::X; use crate::c::Y;"),
        ("src/b.rs", "use crate::a::X;"),
        ("src/c.rs", "use crate::a::X;"),
        ("src/d.rs", "use crate::e::X;"),
        ("src/e.rs", "use crate::d::X;"),
        ("src/f.rs", "use crate::a::X;"),
    ]));
    let cycles = find_cycles(&g);
    let paths: Vec<&[String]> = cycles.iter().map(|c| c.path.as_slice()).collect();
    assert_eq!(paths, [["a", "b", "a"], ["d", "e", "d"]]);
    let text = describe_cycle(&g, &cycles[0]);
    assert!(text.contains("(all of a, b, c reach each other)"), "{text}");
}

#[test]
fn an_acyclic_graph_passes_and_renders_sorted() {
    let g = build_graph(&files(&[
        ("src/lib.rs", "pub mod a; pub mod b; pub mod c;"),
        ("src/a.rs", "use crate::c::X;\nuse crate::b::Y;"),
        ("src/b.rs", "use crate::c::X;"),
        ("src/c.rs", "use super::x; use crate::c::own;"),
        ("src/main.rs", "use hexpilot::a;"),
    ]));
    assert!(find_cycles(&g).is_empty());
    assert_eq!(render(&g), "a -> b, c\nb -> c\nc -> (none)\n");
}

#[test]
fn comments_doc_links_and_strings_are_not_dependencies() {
    let g = build_graph(&files(&[
        ("src/a.rs", "//! See [`crate::b::Thing`].\n/// Like crate::b.\nfn f() {}\n"),
        ("src/b.rs", "/* crate::a /* nested */ crate::a */ const S: &str = \"crate::a\";\n"),
        ("src/c.rs", "const R: &str = r#\"crate::a \"quoted\"\"#; const Q: char = '\"';\n"),
        ("src/d.rs", "fn g<'a>(x: &'a str) -> &'a str { x } // crate::a\nuse mycrate::a;\n"),
    ]));
    assert!(g.edges.is_empty(), "{:?}", g.edges);
}

#[test]
fn the_binary_reaches_the_library_as_hexpilot() {
    let g = build_graph(&files(&[
        ("src/cli/mod.rs", "use hexpilot::planner::Plan;\nuse crate::cli::x;"),
        ("src/planner/mod.rs", ""),
    ]));
    assert_eq!(render(&g), "cli -> planner\nplanner -> (none)\n");
}

#[test]
fn purity_flags_the_core_with_file_and_line_but_not_the_shell_or_comments() {
    let bad = purity_violations(&files(&[
        ("src/planner/x.rs", "// tokio in a comment\nlet t = std::time::Instant::now();\n"),
        ("src/mission/y.rs", "let m: HashMap<u8, u8> = x; let s = \"std::net\";\n"),
        ("src/runtime/loop.rs", "let t = Instant::now(); tokio::spawn(f);"),
        ("src/cli/run.rs", "use std::net::UdpSocket;"),
        ("src/main.rs", "let t = SystemTime::now();"),
    ]));
    assert_eq!(
        bad,
        vec![
            "src/planner/x.rs:2: `Instant::now`, `std::time::Instant` (reads the wall clock)",
            "src/mission/y.rs:1: `HashMap<` (hash-ordered iteration)",
        ]
    );
}

#[test]
fn the_graph_block_is_replaced_between_the_markers_only() {
    let doc = format!("# A\n{GRAPH_BEGIN}\nold\n{GRAPH_END}\ntail\n");
    let new = with_graph(&doc, "a -> (none)\n").expect("markers present");
    assert_eq!(new, format!("# A\n{GRAPH_BEGIN}\n```text\na -> (none)\n```\n{GRAPH_END}\ntail\n"));
    assert_eq!(with_graph(&new, "a -> (none)\n").as_deref(), Some(new.as_str()));
    assert!(with_graph("no markers", "").is_none());
}
