//! The README's quick-start blocks name files that exist: every path a
//! command reads is shipped, made by an earlier command of the block, or
//! marked `<…>` as the user's own; outputs follow an output flag.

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
