//! The module structure (issues 11, 33): read the `crate::`/`super::` paths
//! of every file under src/ (tests left out), and check that every module
//! has a stage, that no stage imports a later one (robot, scene → sim →
//! recording → identify → verify → pipeline → plan → report → study → the
//! binary's commands), that identify's concerns import only earlier ones,
//! and that no import circle appears inside a module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Circles among sibling files that exist today (each sorted).
const KNOWN_CIRCLES: &[&[&str]] = &[];

const STAGES: &[(&str, usize)] = &[
    ("toml_arrays", 0),
    ("robot", 0),
    ("scene", 1),
    ("sim", 2),
    ("recording", 3),
    ("identify", 4),
    ("verify", 5),
    ("pipeline", 6),
    ("plan", 7),
    ("report", 8),
    ("study", 9),
    // The binary's handlers, over everything (their `planecal::` imports
    // are the library's public face; `crate::` is the binary's own).
    ("commands", 10),
];

type Module = Vec<String>;

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn module_of(path: &Path) -> (Module, bool) {
    let rel = path.strip_prefix("src").unwrap().with_extension("");
    let mut parts: Module = rel
        .iter()
        .map(|s| s.to_string_lossy().into_owned())
        .collect();
    let dir_module = matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    );
    if dir_module {
        parts.pop();
    }
    (parts, dir_module)
}

/// Module → the modules its non-test code names.
fn graph() -> BTreeMap<Module, BTreeSet<Module>> {
    let mut paths = vec![];
    files(Path::new("src"), &mut paths);
    let modules: BTreeSet<Module> = paths.iter().map(|p| module_of(p).0).collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for p in &paths {
        let (me, dir_module) = module_of(p);
        let text = std::fs::read_to_string(p).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let bytes = code.as_bytes();
        for (at, kind) in code
            .match_indices("crate::")
            .map(|(i, _)| (i, "crate"))
            .chain(code.match_indices("super::").map(|(i, _)| (i, "super")))
        {
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let rest = &code[at + kind.len() + 2..];
            let segs: Vec<String> = rest
                .split("::")
                .map(|s| {
                    s.chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect::<String>()
                })
                .take_while(|s| !s.is_empty())
                .collect();
            let mut target: Module = if kind == "crate" {
                vec![]
            } else {
                let mut b = me.clone();
                if !dir_module {
                    b.pop();
                }
                b
            };
            if kind == "super" && dir_module {
                target.pop();
            }
            target.extend(segs);
            let found = (1..=target.len())
                .rev()
                .map(|k| target[..k].to_vec())
                .find(|m| modules.contains(m));
            if let Some(t) = found {
                let inside = t.len() < me.len() && me[..t.len()] == t[..];
                if t != me && !inside {
                    edges.entry(me.clone()).or_default().insert(t);
                }
            }
        }
    }
    edges
}

/// Strongly connected components of more than one module among `nodes`.
fn circles(
    nodes: &BTreeSet<Module>,
    edges: &BTreeMap<Module, BTreeSet<Module>>,
) -> Vec<Vec<String>> {
    // Reachability closure (the graphs are tens of nodes).
    let reach = |from: &Module| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.clone()];
        while let Some(m) = todo.pop() {
            for n in edges
                .get(&m)
                .into_iter()
                .flatten()
                .filter(|n| nodes.contains(*n))
            {
                if seen.insert(n.clone()) {
                    todo.push(n.clone());
                }
            }
        }
        seen
    };
    let r: BTreeMap<&Module, BTreeSet<Module>> = nodes.iter().map(|n| (n, reach(n))).collect();
    let mut out: BTreeSet<Vec<String>> = BTreeSet::new();
    for a in nodes {
        let mut c: Vec<String> = nodes
            .iter()
            .filter(|b| r[a].contains(*b) && r[*b].contains(a))
            .map(|b| b.join("/"))
            .collect();
        if c.len() > 1 {
            c.sort();
            out.insert(c);
        }
    }
    out.into_iter().collect()
}

#[test]
fn no_stage_imports_a_later_one() {
    let stage: BTreeMap<&str, usize> = STAGES.iter().copied().collect();
    let mut bad = vec![];
    for (from, tos) in graph() {
        for to in tos {
            if let (Some(a), Some(b)) = (stage.get(from[0].as_str()), stage.get(to[0].as_str()))
                && b > a
            {
                bad.push(format!("{} -> {}", from.join("/"), to.join("/")));
            }
        }
    }
    assert!(bad.is_empty(), "later-stage imports: {bad:?}");
}

/// The identify stage's concerns, each importing only earlier ones (or
/// its own level): what the cell observed and the error model, then the
/// identifiability analysis, the fit's quality (from the analysis's
/// effective parameters), and the solver (whose robust loss reads the
/// quality's noise estimate and whose re-selection is the analysis's).
const IDENTIFY: &[(&str, usize)] = &[
    ("data", 0),
    ("model", 0),
    ("analysis", 1),
    ("quality", 2),
    ("solve", 3),
];

#[test]
fn every_module_has_a_stage() {
    // A module the order does not know would pass the checks unseen.
    let mut paths = vec![];
    files(Path::new("src"), &mut paths);
    let known: BTreeSet<&str> = STAGES.iter().map(|s| s.0).collect();
    let concerns: BTreeSet<&str> = IDENTIFY.iter().map(|s| s.0).collect();
    let mut unknown = BTreeSet::new();
    for p in &paths {
        let (m, _) = module_of(p);
        match m.first().map(String::as_str) {
            None => {} // lib.rs, main.rs: the roots
            Some(top) if !known.contains(top) => {
                unknown.insert(m.join("/"));
            }
            Some("identify") if m.len() > 1 && !concerns.contains(m[1].as_str()) => {
                unknown.insert(m.join("/"));
            }
            _ => {}
        }
    }
    assert!(unknown.is_empty(), "modules with no stage: {unknown:?}");
}

#[test]
fn the_identify_concerns_import_only_earlier_ones() {
    let rank: BTreeMap<&str, usize> = IDENTIFY.iter().copied().collect();
    let concern = |m: &Module| {
        (m.len() > 1 && m[0] == "identify")
            .then(|| rank.get(m[1].as_str()).map(|r| (m[1].clone(), *r)))
            .flatten()
    };
    let mut bad = vec![];
    for (from, tos) in graph() {
        let Some((a, ra)) = concern(&from) else {
            continue;
        };
        for to in tos {
            if let Some((b, rb)) = concern(&to)
                && a != b
                && rb > ra
            {
                bad.push(format!("{} -> {}", from.join("/"), to.join("/")));
            }
        }
    }
    assert!(bad.is_empty(), "later-concern imports: {bad:?}");
}

#[test]
fn no_new_import_circle_inside_a_module() {
    let g = graph();
    let mut by_top: BTreeMap<String, BTreeSet<Module>> = BTreeMap::new();
    for m in g.keys().chain(g.values().flatten()) {
        if m.len() >= 2 {
            by_top.entry(m[0].clone()).or_default().insert(m.clone());
        }
    }
    let known: Vec<Vec<String>> = KNOWN_CIRCLES
        .iter()
        .map(|c| c.iter().map(|s| s.to_string()).collect())
        .collect();
    let mut found = vec![];
    for nodes in by_top.values() {
        found.extend(circles(nodes, &g));
    }
    let new: Vec<_> = found.iter().filter(|c| !known.contains(c)).collect();
    assert!(new.is_empty(), "new import circles: {new:?}");
    // The checker sees the circles it is told of (it would pass vacuously otherwise).
    for k in &known {
        assert!(
            found.contains(k),
            "{k:?} is gone: take it off KNOWN_CIRCLES"
        );
    }
}

#[test]
fn the_circle_finder_finds_a_circle() {
    // a → b → c → a is one circle; d → a is not in it.
    let m = |s: &str| vec!["x".to_string(), s.to_string()];
    let nodes: BTreeSet<Module> = ["a", "b", "c", "d"].iter().map(|s| m(s)).collect();
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (f, t) in [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")] {
        edges.entry(m(f)).or_default().insert(m(t));
    }
    assert_eq!(circles(&nodes, &edges), vec![vec!["x/a", "x/b", "x/c"]]);
}

#[test]
fn every_source_file_reads_in_one_sitting() {
    // STYLE.md: files of 100-400 lines.
    let mut paths = vec![];
    files(Path::new("src"), &mut paths);
    let long: Vec<String> = paths
        .iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(p).unwrap().lines().count();
            (n > 400).then(|| format!("{}: {n} lines", p.display()))
        })
        .collect();
    assert!(long.is_empty(), "{long:?}");
}

/// The functions of `text` longer than `max` lines (signature to closing
/// brace) without a `Long:` note in the doc comment above them: (line, name, lines).
fn long_functions(text: &str, max: usize) -> Vec<(usize, String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = vec![];
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        let t = ["pub(crate) ", "pub(super) ", "pub "]
            .iter()
            .fold(t, |t, p| t.strip_prefix(p).unwrap_or(t));
        let t = t.strip_prefix("const ").unwrap_or(t);
        let Some(rest) = t.strip_prefix("fn ") else {
            continue;
        };
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened, mut end) = (0i32, false, i);
        'scan: for (j, m) in lines.iter().enumerate().skip(i) {
            // Strings, character literals and comments hold no braces that count.
            let code = m.split("//").next().unwrap_or("");
            let mut in_str = false;
            let mut prev = ' ';
            for c in code.replace("'{'", "").replace("'}'", "").chars() {
                match c {
                    '"' if prev != '\\' => in_str = !in_str,
                    '{' if !in_str => {
                        depth += 1;
                        opened = true;
                    }
                    '}' if !in_str => depth -= 1,
                    _ => {}
                }
                prev = c;
            }
            end = j;
            if (opened && depth == 0) || (!opened && code.trim_end().ends_with(';')) {
                break 'scan;
            }
        }
        let n = end - i + 1;
        let noted = lines[..i]
            .iter()
            .rev()
            .take_while(|l| l.trim_start().starts_with("///") || l.trim_start().starts_with("#["))
            .any(|l| l.contains("Long:"));
        if n > max && !noted {
            out.push((i + 1, name, n));
        }
    }
    out
}

#[test]
fn no_function_over_80_lines_without_a_note_saying_why() {
    let mut paths = vec![];
    files(Path::new("src"), &mut paths);
    let mut long = vec![];
    for p in &paths {
        let text = std::fs::read_to_string(p).unwrap();
        for (line, name, n) in long_functions(&text, 80) {
            long.push(format!("{}:{line} {name}: {n} lines", p.display()));
        }
    }
    assert!(long.is_empty(), "{long:#?}");
}

#[test]
fn the_length_check_counts_a_function_to_its_closing_brace() {
    let body: String = (0..81)
        .map(|k| format!("    let _x{k} = \"{{\";\n"))
        .collect();
    let text = format!("fn short() {{}}\n\n/// Doc.\npub fn long() {{\n{body}}}\n");
    assert_eq!(long_functions(&text, 80), vec![(4, "long".to_string(), 83)]);
    let noted = text.replace("/// Doc.", "/// Long: a test.");
    assert!(long_functions(&noted, 80).is_empty());
}
