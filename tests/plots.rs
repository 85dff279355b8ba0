//! `calibrate --plot` and `analyze --plot`: pictures are written whole, and a
//! path that cannot be written is a clear error.

mod common;

use common::run;

fn is_png(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

#[test]
fn calibrate_plots_residuals_before_and_after() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("residuals.png");
    let o = run(&[
        "calibrate",
        "recordings/three_plates.mcap",
        "--plot",
        png.to_str().unwrap(),
    ]);
    // three_plates is deficient (exit 0) and calibrated: two panels.
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(is_png(&png));
    let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "no temporary file left behind");
}

#[test]
fn analyze_plots_the_spectra_even_when_unobservable() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("spectrum.png");
    let o = run(&[
        "analyze",
        "--scene",
        "parallel_plates",
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3));
    assert!(is_png(&png));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("wrote {}", png.display())), "{err}");
}

#[test]
fn an_unwritable_plot_path_is_a_one_line_error() {
    let o = run(&[
        "analyze",
        "--scene",
        "three_plates",
        "--plot",
        "/nonexistent/dir/spectrum.png",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/dir/spectrum.png"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
