//! The README and docs/: the quick-start block names files that exist
//! (every path a command reads is shipped, made by an earlier command of
//! the block, or marked `<…>` as the user's own; outputs follow an output
//! flag), the README stays short, and no link leaves the repository.

use std::path::Path;

/// Flags whose value is written, not read.
const OUTPUTS: [&str; 9] = [
    "--out",
    "--json",
    "--urdf-out",
    "--plot",
    "--png",
    "--scene-out",
    "--corrections-out",
    "--ur-kinematics-out",
    "--kinematics-out",
];

/// Files a block's commands make (besides their output flags).
fn made_by(words: &[&str]) -> Vec<String> {
    // `sim --scene S` without --out writes recordings/<name>.mcap and
    // recordings/<name>-<session>.mcap.
    if words.first() != Some(&"sim") || words.contains(&"--out") {
        return vec![];
    }
    let scene = words
        .iter()
        .position(|w| *w == "--scene")
        .map(|i| words[i + 1])
        .unwrap_or("");
    let session = words
        .iter()
        .position(|w| *w == "--session")
        .map(|i| format!("-{}", words[i + 1]))
        .unwrap_or_default();
    vec![format!("recordings/{scene}{session}.mcap")]
}

#[test]
fn readme_commands_read_files_that_exist() {
    let text = std::fs::read_to_string("README.md").unwrap();
    let block = text
        .split("Other runs")
        .nth(1)
        .and_then(|t| t.split("```").nth(1))
        .expect("the Other runs block");
    let mut outputs: Vec<String> = vec![];
    let mut missing = vec![];
    for line in block.lines() {
        let line = line.split("   #").next().unwrap();
        for cmd in line.split("&&") {
            let words: Vec<&str> = cmd
                .split_whitespace()
                .skip_while(|w| {
                    *w == "cargo" || *w == "run" || w.starts_with("--release") || *w == "--"
                })
                .collect();
            outputs.extend(made_by(&words));
            for (i, w) in words.iter().enumerate() {
                let file = [".toml", ".mcap", ".csv", ".urdf", ".yaml", ".png", ".json"]
                    .iter()
                    .any(|e| w.ends_with(e));
                let output = i > 0 && OUTPUTS.contains(&words[i - 1]);
                if output {
                    outputs.push(w.to_string());
                }
                if !file || output || w.starts_with('<') || outputs.iter().any(|o| o == w) {
                    continue;
                }
                if !Path::new(w).exists() {
                    missing.push(format!("{w} in `{}`", cmd.trim()));
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "README names files that do not exist: {missing:#?}"
    );
}

/// The README is a short entry (≤ 300 lines); the reference is in docs/.
/// Every relative link of README.md and docs/*.md resolves to a file of
/// the repository, and none points outside it.
#[test]
fn the_readme_is_short_and_links_stay_in_the_repository() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    assert!(
        readme.lines().count() <= 300,
        "{} lines",
        readme.lines().count()
    );
    let root = std::fs::canonicalize(".").unwrap();
    let mut files = vec![Path::new("README.md").to_path_buf()];
    for e in std::fs::read_dir("docs").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            files.push(p);
        }
    }
    let mut bad = vec![];
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let dir = f.parent().unwrap();
        // Markdown link targets: `](target)`.
        for part in text.split("](").skip(1) {
            let target = part.split([')', ' ']).next().unwrap();
            if target.starts_with("http") || target.starts_with('#') || target.is_empty() {
                continue;
            }
            let path = dir.join(target.split('#').next().unwrap());
            match std::fs::canonicalize(&path) {
                Ok(p) if p.starts_with(&root) => {}
                _ => bad.push(format!("{}: {target}", f.display())),
            }
        }
        if text.contains("../shared") {
            bad.push(format!("{}: names ../shared", f.display()));
        }
    }
    assert!(
        bad.is_empty(),
        "links that do not resolve inside the repository: {bad:#?}"
    );
}
