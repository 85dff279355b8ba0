//! Every command shown in README.md and docs/*.md runs as shown, and every
//! figure a `console` block quotes is still printed (issue 20, item 4).
//!
//! The docs' conventions, which this harness enforces:
//! - A ```` ```console ```` block holds `$ command` lines, each followed by
//!   lines its output (stdout, then stderr) must contain, in order; other
//!   output lines may come between. `[..]` in a line matches any text (a
//!   timing, a path); `[exit N]` states a non-zero exit code.
//! - In any other command block, every line starting with `cargo` or
//!   `planecal` is run (after `\` continuations are joined; `&&` chains in
//!   order) and must exit 0, or the code its comment gives as `[exit N]`.
//! - A command holding a `<…>` placeholder (the user's own file) is not run.
//! - Any other line of a command block that this harness cannot or should
//!   not run (the tests themselves, benches, the full study) carries
//!   `[not run: why]` in its comment. A bare unknown command fails the test.
//!
//! Commands run in a scratch folder holding the repository's scenes, robots
//! and a copy of recordings; `/tmp/` in a command is the scratch's own.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One command of a block, with what its output must hold.
#[derive(Debug)]
struct Step {
    line: String,
    command: String,
    expect: Vec<String>,
    exit: i32,
}

/// `text`'s fenced blocks as (info string, body lines).
fn blocks(text: &str) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let mut open: Option<(String, Vec<String>)> = None;
    for line in text.lines() {
        if let Some(info) = line.strip_prefix("```") {
            match open.take() {
                Some(b) => out.push(b),
                None => open = Some((info.trim().to_string(), vec![])),
            }
        } else if let Some((_, body)) = open.as_mut() {
            body.push(line.to_string());
        }
    }
    out
}

/// The command part of a line and its comment (after `   #` or ` # `).
fn split_comment(line: &str) -> (&str, &str) {
    match line.find(" # ").or_else(|| line.find("   #")) {
        Some(i) => (line[..i].trim(), line[i..].trim_start_matches([' ', '#'])),
        None => (line.trim(), ""),
    }
}

fn stated_exit(text: &str) -> i32 {
    text.split("[exit ")
        .nth(1)
        .and_then(|t| t.split(']').next())
        .map_or(0, |n| n.trim().parse().expect("[exit N] holds a number"))
}

/// The steps of one file, and the lines it may not run (with why), or the
/// problems that make it fail.
fn steps(text: &str) -> (Vec<Step>, Vec<String>, Vec<String>) {
    let (mut steps, mut skipped, mut problems) = (Vec::new(), Vec::new(), Vec::new());
    for (info, body) in blocks(text) {
        if ["toml", "yaml", "json", "text", "xml"].contains(&info.as_str()) {
            continue;
        }
        if info == "console" {
            for line in body {
                if let Some(cmd) = line.strip_prefix("$ ") {
                    steps.push(Step {
                        line: line.clone(),
                        command: cmd.trim().to_string(),
                        expect: vec![],
                        exit: 0,
                    });
                } else if let Some(last) = steps.last_mut() {
                    if line.trim().starts_with("[exit ") {
                        last.exit = stated_exit(&line);
                    } else if !line.trim().is_empty() {
                        last.expect.push(line.trim_end().to_string());
                    }
                } else {
                    problems.push(format!("console block output before any `$ `: {line}"));
                }
            }
            continue;
        }
        let joined = body.join("\n").replace("\\\n", " ");
        for line in joined.lines().filter(|l| !l.trim().is_empty()) {
            if line.trim_start().starts_with('#') {
                continue; // a comment line
            }
            let (command, comment) = split_comment(line);
            if command.is_empty() {
                continue; // a comment line
            }
            if comment.contains("[not run: ") {
                skipped.push(line.trim().to_string());
                continue;
            }
            let runnable = command.starts_with("cargo run") || command.starts_with("planecal ");
            if !runnable {
                problems.push(format!("neither run nor marked [not run: why]: {line}"));
                continue;
            }
            if command.contains('<') {
                skipped.push(format!("placeholder: {}", line.trim()));
                continue;
            }
            for part in command.split("&&") {
                steps.push(Step {
                    line: line.trim().to_string(),
                    command: part.trim().to_string(),
                    expect: vec![],
                    exit: stated_exit(comment),
                });
            }
        }
    }
    (steps, skipped, problems)
}

/// The planecal arguments of `cargo run [--release] [--] …` or `planecal …`.
fn arguments(command: &str, tmp: &Path) -> Vec<String> {
    let mut words = command.split_whitespace().peekable();
    if words.peek() == Some(&"planecal") {
        words.next();
    } else {
        words.next(); // cargo
        words.next(); // run
        while words
            .peek()
            .is_some_and(|w| *w == "--release" || *w == "-q")
        {
            words.next();
        }
        if words.peek() == Some(&"--") {
            words.next();
        }
    }
    let tmp = format!("{}/", tmp.display());
    words.map(|w| w.replace("/tmp/", &tmp)).collect()
}

/// Whether `line` is `pattern` (both trimmed), whose `[..]` parts match any
/// text.
fn matches(pattern: &str, line: &str) -> bool {
    let (pattern, line) = (pattern.trim(), line.trim());
    let parts: Vec<&str> = pattern.split("[..]").collect();
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if parts.len() == 1 {
        return line == pattern;
    }
    let Some(mut rest) = line.strip_prefix(first) else {
        return false;
    };
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    rest.ends_with(last)
}

/// A scratch folder holding the repository's inputs (recordings copied:
/// commands write there).
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for linked in ["scenes", "robots"] {
        std::os::unix::fs::symlink(root.join(linked), dir.path().join(linked)).unwrap();
    }
    copy_dir(&root.join("recordings"), &dir.path().join("recordings"));
    std::fs::create_dir(dir.path().join("tmp")).unwrap();
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// Runs every step of a document; returns the problems (each command that
/// failed or no longer prints a quoted line) and the lines not run.
fn problems_of(text: &str) -> (Vec<String>, Vec<String>, usize) {
    let (steps, skipped, mut problems) = steps(text);
    let dir = scratch();
    let mut seen: HashMap<String, (i32, String)> = HashMap::new();
    for s in &steps {
        let (code, out) = seen.entry(s.command.clone()).or_insert_with(|| {
            let o = Command::new(env!("CARGO_BIN_EXE_planecal"))
                .args(arguments(&s.command, dir.path()))
                .current_dir(dir.path())
                .output()
                .unwrap();
            let out = format!(
                "{}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
            (o.status.code().unwrap_or(-1), out)
        });
        if *code != s.exit {
            problems.push(format!(
                "`{}` exited {code}, not {}:\n{out}",
                s.line, s.exit
            ));
            continue;
        }
        let mut lines = out.lines();
        for want in &s.expect {
            if !lines.any(|l| matches(want, l)) {
                problems.push(format!(
                    "`{}` no longer prints (in order): {want}\n{out}",
                    s.command
                ));
                break;
            }
        }
    }
    (problems, skipped, steps.len())
}

fn check(file: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    let (problems, skipped, run) = problems_of(&text);
    eprintln!("{file}: {run} commands run, not run: {skipped:#?}");
    assert!(problems.is_empty(), "{file}:\n{}", problems.join("\n"));
}

/// A figure the command no longer prints fails the document; the printed
/// one passes (so neither a harness that fails everything nor one that
/// passes everything would do).
#[test]
fn a_stale_figure_fails_and_the_printed_one_passes() {
    let doc = |figure: &str| {
        format!(
            "```console\n$ planecal calibrate recordings/three_plates.mcap\n  condition number {figure}\ndecision: ACCEPTED\n```\n"
        )
    };
    let (ok, _, run) = problems_of(&doc("338"));
    assert_eq!((ok.len(), run), (0, 1), "{ok:?}");
    let (stale, _, _) = problems_of(&doc("328"));
    assert_eq!(stale.len(), 1);
    assert!(
        stale[0].contains("no longer prints (in order):   condition number 328"),
        "{}",
        stale[0]
    );
}

#[test]
fn matching_follows_the_stated_rules() {
    assert!(matches("condition number 338", "  condition number 338"));
    assert!(!matches("condition number 338", "  condition number 3381"));
    let line = "simulated 338.2 s in 3.24 s wall";
    assert!(matches("simulated 338.2 s in [..] s wall", line));
    assert!(matches("[..] in [..] s [..]", line));
    assert!(!matches("in [..] s wall", line));
    assert!(!matches("simulated 338.1 s in [..] s wall", line));
    assert!(!matches("simulated [..] s", line));
    let (s, skipped, problems) = steps(
        "```\ncargo run sim --scene <x.toml>\ncargo run -- calibrate a.mcap   # [exit 5]\ncargo bench   # [not run: a bench]\nls\n```\n```console\n$ planecal fk --help\nUsage[..]\n[exit 2]\n```\n",
    );
    assert_eq!(skipped.len(), 2);
    assert_eq!(problems, vec!["neither run nor marked [not run: why]: ls"]);
    assert_eq!((s[0].exit, s[1].exit, s[1].expect.len()), (5, 2, 1));
    let tmp = PathBuf::from("/x");
    assert_eq!(
        arguments("cargo run --release -- study --out /tmp/s", &tmp),
        ["study", "--out", "/x/s"]
    );
}

macro_rules! doc_tests {
    ($($name:ident => $file:literal),* $(,)?) => {
        $(#[test] fn $name() { check($file); })*

        /// Every markdown file of the docs has its test here.
        #[test]
        fn every_doc_file_is_checked() {
            let mut listed = vec![$($file),*];
            listed.sort();
            let mut found: Vec<String> = std::fs::read_dir("docs").unwrap()
                .map(|e| format!("docs/{}", e.unwrap().file_name().to_string_lossy()))
                .filter(|f| f.ends_with(".md"))
                .chain(["README.md".to_string()])
                .collect();
            found.sort();
            assert_eq!(listed, found);
        }
    };
}

doc_tests! {
    readme => "README.md",
    calibration => "docs/calibration.md",
    development => "docs/development.md",
    effects => "docs/effects.md",
    real_cells => "docs/real_cells.md",
    recordings => "docs/recordings.md",
    robots => "docs/robots.md",
    running_the_study => "docs/running_the_study.md",
    scenes => "docs/scenes.md",
    study => "docs/study.md",
    study_physics => "docs/study_physics.md",
}
