//! `planecal view`: what the picture is made of (the seek state of the
//! recording at that moment), the picture itself, its determinism, the
//! README's copy, and bad input.

use std::path::Path;
use std::process::Command;

use planecal::recording::{Group, Recording, scene_at};

const COMMITTED: &str = "recordings/three_plates.mcap";

fn view(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_planecal"))
        .arg("view")
        .args(args)
        .output()
        .unwrap()
}

/// (width, height, RGBA pixels) of a PNG.
fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "plotters writes RGB");
    (info.width, info.height, buf[..info.buffer_size()].to_vec())
}

#[test]
fn the_cell_at_a_moment_is_what_a_seek_keeps() {
    let rec = Recording::read(Path::new(COMMITTED)).unwrap();
    let at = 120.0;
    let cell = scene_at(Path::new(COMMITTED), Some(at)).unwrap();
    assert!(cell.notes.is_empty(), "{:?}", cell.notes);
    assert_eq!(cell.at_s, at);
    let made = |k: usize| {
        rec.observed
            .contacts
            .iter()
            .filter(|c| c.plate == k && c.time_ns as f64 <= at * 1e9)
            .count()
    };
    // Sequential layout: plate1 is done, plate2 under way, the rest to come.
    let counts: Vec<usize> = cell.plates.iter().map(|p| p.contacts).collect();
    assert_eq!(counts, (0..4).map(made).collect::<Vec<_>>());
    assert!(
        counts[0] == 40 && counts[1] > 0 && counts[1] < 40,
        "{counts:?}"
    );
    let present: Vec<&str> = cell
        .plates
        .iter()
        .filter(|p| p.present)
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(present, ["plate2"]);
    let of = |g: Group| cell.solids.iter().filter(|s| s.group == g).count();
    assert_eq!(of(Group::Contact), counts.iter().sum::<usize>());
    assert_eq!(of(Group::Plate), 1);
    assert!(of(Group::Link) >= 6 && of(Group::Target) == 1);
    // One bone per joint of the actual arm's /tf.
    assert!(cell.bones.len() >= 6);
    // Each contact sphere is at a true ball centre of a contact made by then.
    let truth: Vec<_> = rec
        .truth
        .contacts
        .iter()
        .filter(|t| t.time_ns as f64 <= at * 1e9)
        .collect();
    for s in cell.solids.iter().filter(|s| s.group == Group::Contact) {
        let planecal::recording::Shape::Sphere { centre, .. } = s.shape else {
            panic!("a contact is not a sphere");
        };
        assert!(truth.iter().any(|t| (t.tip_center - centre).norm() < 1e-12));
    }
    // At the end of a sequential run every contact is shown and no plate.
    let end = scene_at(Path::new(COMMITTED), None).unwrap();
    assert_eq!(end.at_s, end.end_s);
    assert_eq!(
        end.plates.iter().map(|p| p.contacts).sum::<usize>(),
        rec.observed.contacts.len()
    );
    assert!(end.plates.iter().all(|p| !p.present));
}

#[test]
fn view_draws_two_views_and_the_plates_colours_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    for p in [&a, &b] {
        let o = view(&[COMMITTED, "--at", "120", "--png", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let said = String::from_utf8_lossy(&o.stderr);
        assert!(
            said.contains("three_plates at 120.0 s of 338.2 s"),
            "{said}"
        );
    }
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    let (w, h, px) = pixels(&a);
    assert_eq!((w, h), (1400, 740));
    // plate2 (orange, shaded, at half alpha) fills part of each half, and
    // plate1's contacts (its blue, unshaded) show in each.
    let orange = |p: &[u8]| p[0] >= 180 && p[0] > p[1] && p[1] > p[2] && p[0] - p[2] >= 70;
    let blue = |p: &[u8]| (0..3).all(|i| (p[i] as i32 - [31, 120, 181][i]).abs() <= 3);
    for half in [0..w / 2, w / 2..w] {
        let count = |f: &dyn Fn(&[u8]) -> bool| {
            (0..h)
                .flat_map(|y| half.clone().map(move |x| (x, y)))
                .filter(|&(x, y)| f(&px[((y * w + x) * 3) as usize..][..3]))
                .count()
        };
        assert!(count(&orange) > 20_000, "no plate2 in {half:?}");
        assert!(count(&blue) > 100, "no plate1 contacts in {half:?}");
    }
}

#[test]
fn the_readme_picture_is_what_its_command_draws() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cell.png");
    let o = view(&[COMMITTED, "--at", "120", "--png", out.to_str().unwrap()]);
    assert!(o.status.success());
    let doc = std::fs::read_to_string("docs/recordings.md").unwrap();
    let cmd = "planecal view recordings/three_plates.mcap --at 120 --png recordings/three_plates_view.png";
    assert!(doc.contains(cmd) && doc.contains("(../recordings/three_plates_view.png)"));
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read("recordings/three_plates_view.png").unwrap(),
        "recordings/three_plates_view.png is stale: regenerate it with `cargo run {cmd}`"
    );
}

#[test]
fn bad_input_is_one_line_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    let cut = dir.path().join("cut.mcap");
    let bytes = std::fs::read(COMMITTED).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    flipped[mid] ^= 0x55;
    let damaged = dir.path().join("damaged.mcap");
    std::fs::write(&damaged, &flipped).unwrap();
    let cases: [(&[&str], i32, &str); 5] = [
        (
            &[COMMITTED, "--at", "400", "--png", png],
            2,
            "after the recording's end",
        ),
        (&[COMMITTED, "--at", "nan", "--png", png], 2, "--at"),
        (
            &["README.md", "--png", png],
            2,
            "README.md: not an MCAP file",
        ),
        (
            &[damaged.to_str().unwrap(), "--png", png],
            2,
            "damaged.mcap: corrupt",
        ),
        (
            &[COMMITTED, "--png", "/nonexistent/dir/x.png"],
            1,
            "/nonexistent/dir/x.png: ",
        ),
    ];
    for (args, code, says) in cases {
        let o = view(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(
            err.contains(says) && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
        assert!(!Path::new(png).exists());
    }
    // A file cut short draws what it has, and says so.
    let o = view(&[cut.to_str().unwrap(), "--png", png]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("cut.mcap: cut short"));
    assert!(Path::new(png).exists());
}

#[test]
fn the_start_time_dates_the_picture_but_does_not_move_the_moment() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let o = Command::new(env!("CARGO_BIN_EXE_planecal"))
            .args([
                "sim",
                "--scene",
                "tests/fixtures/small.toml",
                "--mode",
                "kinematic",
            ])
            .args(["--quiet", "--out"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let a = run("a.mcap", &[]);
    let b = run("b.mcap", &["--start-time", "2026-12-15T09:30:00+01:00"]);
    for at in [Some(0.0), Some(3.5), None] {
        let (ca, cb) = (scene_at(&a, at).unwrap(), scene_at(&b, at).unwrap());
        assert_eq!(ca.start.rfc3339(), "2000-01-01T00:00:00Z");
        assert_eq!(cb.start.rfc3339(), "2026-12-15T08:30:00Z");
        assert_eq!((ca.at_s, ca.end_s), (cb.at_s, cb.end_s));
        assert_eq!(
            (&ca.solids, &ca.bones, &ca.plates),
            (&cb.solids, &cb.bones, &cb.plates)
        );
    }
    assert!(
        scene_at(&a, Some(3.5))
            .unwrap()
            .plates
            .iter()
            .any(|p| p.contacts > 0)
    );
}

#[test]
fn at_each_contact_the_arm_drawn_touches_it() {
    // The arm is composed from /tf (published at the joint-state rate), so
    // at a contact's stamp its tip is where that contact's ball centre was,
    // to within one joint-state period of the slow approach (the scene's
    // 20 Hz and 5 mm/s: 0.25 mm). Contacts used to be stamped after the
    // retract, 50-59 mm away.
    let rec = Recording::read(Path::new(COMMITTED)).unwrap();
    let mut worst: f64 = 0.0;
    let pairs = rec.observed.contacts.iter().zip(&rec.truth.contacts);
    for (n, (c, t)) in pairs.enumerate().step_by(7) {
        let cell = scene_at(Path::new(COMMITTED), Some(c.time_ns as f64 * 1e-9)).unwrap();
        // The moment of a contact includes it.
        assert_eq!(cell.plates.iter().map(|p| p.contacts).sum::<usize>(), n + 1);
        let tip = cell.tip.expect("the tip link is on /tf");
        worst = worst.max((tip - t.tip_center).norm());
    }
    assert!(worst < 0.5e-3, "tip {:.3} mm from a contact", worst * 1e3);
}
