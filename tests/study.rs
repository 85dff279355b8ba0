//! `study`: one seed of every cell, and shards that merge into the same runs.

mod common;

use common::run;

#[test]
fn shards_merge_into_the_same_runs_as_one_study() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let o = run(&[
        "study",
        "--seeds",
        "1",
        "--quiet",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(whole.with_extension("md")).unwrap();
    assert!(
        md.contains("flagged unobservable in every seed (paper: diverged)"),
        "{md}"
    );
    assert!(md.contains("| I (three_plates) | I | 1 |"));
    let runs = std::fs::read_to_string(whole.join("runs.jsonl")).unwrap();
    assert_eq!(runs.lines().count(), 27);

    let shards = dir.path().join("shards");
    for k in ["0/2", "1/2"] {
        let o = run(&[
            "study",
            "--seeds",
            "1",
            "--quiet",
            "--shard",
            k,
            "--out",
            shards.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let merged = dir.path().join("merged");
    let files = [
        shards.join("shard-0-of-2.jsonl"),
        shards.join("shard-1-of-2.jsonl"),
    ];
    let o = run(&[
        "study",
        "merge",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(merged.join("runs.jsonl")).unwrap(),
        runs,
        "shards differ from the whole study"
    );
}

#[test]
fn bad_shard_specs_are_rejected() {
    for s in ["2/2", "x/3", "1"] {
        let o = run(&["study", "--seeds", "1", "--shard", s]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("--shard"));
    }
}
