//! What `calibrate` and `check` read: recordings, or a real cell's
//! contacts (CSV) or ROS 2 bag with its plates file; the flags that name
//! them, and the reading, with the repeated-input checks.

use std::path::{Path, PathBuf};

use anyhow::anyhow;

use super::Failure;
use planecal::identify::Dataset;
use planecal::identify::data::{from_cell, from_recordings};
use planecal::pipeline::{Warning, WarningCode};
use planecal::recording::{Recording, Scope};
use planecal::robot::{Chain, PerturbationBounds};
use planecal::scene::{CellPlates, Scene};
use planecal::verify::TruthSet;

/// The inputs: recordings, or a cell's contacts or bag with its plates.
#[derive(Debug, clap::Args)]
pub struct InputArgs {
    /// Recordings (MCAP) made by `sim` or in the same format.
    #[arg(required_unless_present_any = ["contacts", "bag"], value_name = "RECORDING")]
    pub recordings: Vec<PathBuf>,
    /// A real cell's contacts as CSV (header `plate,<joint names>`, radians),
    /// instead of recordings; needs --plates and --urdf.
    #[arg(long, value_name = "CSV", conflicts_with = "recordings", requires_all = ["plates", "urdf"])]
    pub contacts: Option<PathBuf>,
    /// A ROS 2 bag (rosbag2 MCAP storage, CDR) instead of recordings: joint
    /// states and probe triggers; needs --trigger-topic, --plates and --urdf.
    #[arg(long, value_name = "BAG.mcap", conflicts_with_all = ["recordings", "contacts"], requires_all = ["trigger_topic", "plates", "urdf"])]
    pub bag: Option<PathBuf>,
    /// With --bag: the probe trigger topic (sensor_msgs/msg/JointState latched
    /// at the contact with header.frame_id = plate, or std_msgs/msg/String = plate).
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    pub trigger_topic: Option<String>,
    /// With --bag: the joint states topic (sensor_msgs/msg/JointState).
    #[arg(long, value_name = "TOPIC", default_value = "/joint_states")]
    pub joint_states_topic: String,
    /// The cell's plates (TOML: the scene's [[plates]] keys, [noise], ball_radius_mm).
    #[arg(long, value_name = "PLATES.toml")]
    pub plates: Option<PathBuf>,
}

/// The inputs of a calibration, from recordings or from a real cell's files.
pub struct Loaded {
    pub data: Dataset,
    pub truth: TruthSet,
    /// The error bounds the inputs state: the first recording's scene's, a
    /// plates file's `[bounds]`.
    pub bounds: Option<PerturbationBounds>,
    /// What the report names as its inputs.
    pub inputs: Vec<String>,
    pub warnings: Vec<Warning>,
    /// For error context and titles.
    pub name: String,
}

fn read_urdf(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(anyhow!("{}: cannot read: {e}", path.display())))
}

fn load_recordings(args: &InputArgs, how: How) -> Result<Loaded, Failure> {
    let mut recs = Vec::new();
    let mut warnings = Vec::new();
    let mut seen: Vec<(String, u64)> = Vec::new();
    for path in &args.recordings {
        let src = path.display().to_string();
        if let Some(first) = same_file(path, &mut seen)?
            && !how.allow_duplicate
        {
            return Err(Failure::Input(anyhow!(
                "{src}: the same file as {first} (identical bytes): its contacts would count twice (--allow-duplicate to use it anyway)"
            )));
        }
        let rec =
            Recording::read_scope(path, Scope::Contacts).map_err(|e| Failure::Input(e.into()))?;
        if let Some(why) = &rec.info.truncated {
            let read = rec.observed.contacts.len();
            let planned = Scene::from_str(&rec.info.scene_text, Path::new(&rec.info.scene_path))
                .map(|s| s.plates.iter().map(|p| p.points).sum::<usize>())
                .ok();
            let lost = planned.map_or(String::new(), |p| {
                format!(" ({p} planned, {} lost)", p.saturating_sub(read))
            });
            warnings.push(Warning::new(
                WarningCode::TruncatedInput,
                format!(
                    "{src}: truncated ({why}); using the {read} contacts of its complete chunks{lost}"
                ),
            ));
        }
        if rec.observed.contacts.is_empty() {
            return Err(Failure::Input(anyhow!(
                "{src}: no probe contacts in the recording"
            )));
        }
        recs.push((src, rec));
    }
    let urdf = match how.urdf {
        Some(p) => Some((read_urdf(p)?, p.display().to_string())),
        None => None,
    };
    let mut data = from_recordings(&recs, urdf.as_ref().map(|(t, s)| (t.as_str(), s.as_str())))
        .map_err(|e| Failure::Input(e.into()))?;
    let truth = TruthSet::from_recordings(&recs, &data);
    warnings.extend(
        truth
            .problems
            .iter()
            .map(|p| Warning::new(WarningCode::GroundTruth, p.clone())),
    );
    let info = &recs[0].1.info;
    let scene = Scene::from_str(&info.scene_text, Path::new(&info.scene_path)).ok();
    // The regions where accuracy matters, as the first recording's scene declares them.
    if let Some(s) = &scene {
        data.regions = s.regions.clone();
    }
    Ok(Loaded {
        data,
        truth,
        // Errors name the files, not the scene they came from.
        name: recs
            .iter()
            .map(|(s, _)| s.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        bounds: scene.map(|s| s.perturbation.stated_robot()),
        inputs: recs.iter().map(|(s, _)| s.clone()).collect(),
        warnings,
    })
}

/// The earlier input with the same bytes as `path`, if any; records it.
/// Only inputs of the same length are read and compared (a single input is
/// never read twice).
fn same_file(path: &Path, seen: &mut Vec<(String, u64)>) -> Result<Option<String>, Failure> {
    let cannot =
        |e: std::io::Error| Failure::Input(anyhow!("{}: cannot read: {e}", path.display()));
    let len = std::fs::metadata(path).map_err(cannot)?.len();
    let mut bytes: Option<Vec<u8>> = None;
    for (src, l) in seen.iter() {
        if *l != len {
            continue;
        }
        if bytes.is_none() {
            bytes = Some(std::fs::read(path).map_err(cannot)?);
        }
        if std::fs::read(src).is_ok_and(|b| Some(&b) == bytes.as_ref()) {
            return Ok(Some(src.clone()));
        }
    }
    seen.push((path.display().to_string(), len));
    Ok(None)
}

/// Contacts read twice are an error (unless allowed: then a warning), and
/// contacts nearly alike (every joint within 1 µrad) a warning.
pub fn check_duplicates(
    data: &Dataset,
    allow: bool,
    warnings: &mut Vec<Warning>,
) -> Result<(), Failure> {
    // Rounding to 5 decimals moves a reading by 5 µrad at most; real
    // repeated touches differ by tens of µrad (the encoders and the arm).
    let (same, close) = planecal::identify::data::duplicates(&data.touches, NEAR);
    let name = |i: usize| {
        let t = &data.touches[i];
        let index = data.touches[..i]
            .iter()
            .filter(|u| u.plate == t.plate && u.session == t.session)
            .count();
        format!(
            "{} #{index} of {}",
            data.plates[t.plate].name, data.sessions[t.session]
        )
    };
    let list = |pairs: &[(usize, usize)]| {
        let shown: Vec<String> = pairs
            .iter()
            .take(3)
            .map(|&(i, j)| format!("{} and {}", name(i), name(j)))
            .collect();
        format!(
            "{}{}",
            shown.join("; "),
            if pairs.len() > 3 { "; ..." } else { "" }
        )
    };
    // Contacts with a twin: identical, or as close as rounding makes them.
    let mut twinned: Vec<usize> = same
        .iter()
        .chain(&close)
        .flat_map(|&(i, j)| [i, j])
        .collect();
    twinned.sort_unstable();
    twinned.dedup();
    let repeated = 2 * twinned.len() >= data.touches.len();
    let message = if !same.is_empty() {
        Some(format!(
            "{} pair(s) of contacts with identical readings ({}): the same data read twice?",
            same.len(),
            list(&same)
        ))
    } else if repeated {
        Some(format!(
            "{} of {} contacts have a twin within {:.0} µrad on every joint ({}): the same contacts given twice, rounded?",
            twinned.len(),
            data.touches.len(),
            NEAR * 1e6,
            list(&close)
        ))
    } else {
        None
    };
    if let Some(message) = message {
        if !allow {
            return Err(Failure::Input(anyhow!(
                "{message} (--allow-duplicate to use them anyway)"
            )));
        }
        warnings.push(Warning::new(WarningCode::DuplicateContacts, message));
    }
    if !close.is_empty() && !repeated {
        warnings.push(Warning::new(
            WarningCode::DuplicateContacts,
            format!(
                "{} pair(s) of contacts whose readings agree within {:.0} µrad on every joint ({}): real readings carry noise; repeated rows?",
                close.len(),
                NEAR * 1e6,
                list(&close)
            ),
        ));
    }
    Ok(())
}

/// Readings this close on every joint (rad, or m) are one reading rounded.
const NEAR: f64 = 1e-5;

/// Where a real cell's contacts come from.
enum Source<'a> {
    Csv(&'a Path),
    Bag(&'a Path, &'a str),
}

/// `--contacts` or `--bag`, with `--plates` and `--urdf` (clap requires them).
fn load_cell(args: &InputArgs, how: How, source: Source) -> Result<Loaded, Failure> {
    let (Some(plates), Some(urdf)) = (&args.plates, how.urdf) else {
        return Err(Failure::Input(anyhow!(
            "--contacts and --bag need --plates and --urdf"
        )));
    };
    let cell = CellPlates::load(plates).map_err(|e| Failure::Input(e.into()))?;
    let mut text = read_urdf(urdf)?;
    let src = urdf.display().to_string();
    if let Some(p) = &cell.probe {
        text = p
            .attach(&text, &src)
            .map_err(|e| Failure::Input(e.into()))?;
    }
    let chain = Chain::from_urdf_str(&text, &src, &cell.base_link, &cell.tip_link)
        .map_err(|e| Failure::Input(e.into()))?;
    let input = match source {
        Source::Csv(p) | Source::Bag(p, _) => p,
    };
    // Each source's touches, its sessions and their stated loads.
    let (touches, sessions, loads) = match source {
        Source::Csv(path) => super::cell_input::csv_touches(path, &cell, &chain)?,
        Source::Bag(path, topic) => super::cell_input::bag_touches(
            path,
            topic,
            &args.joint_states_topic,
            (&cell, plates),
            &chain,
        )?,
    };
    let data = from_cell((&text, &src, chain), &cell, touches, sessions)
        .map_err(|e| Failure::Input(e.into()))?;
    // A contacts file's sessions may state their own payloads.
    let data = Dataset { loads, ..data };
    Ok(Loaded {
        truth: TruthSet::none(&data),
        data,
        bounds: cell.bounds,
        inputs: vec![
            input.display().to_string(),
            plates.display().to_string(),
            src,
        ],
        warnings: vec![],
        name: input.display().to_string(),
    })
}

/// How to read the inputs: the nominal model (`--urdf`), and whether an
/// input repeated is allowed.
#[derive(Clone, Copy)]
pub struct How<'a> {
    pub urdf: Option<&'a Path>,
    pub allow_duplicate: bool,
}

/// The data `args` name: recordings, or a cell's contacts or bag.
pub fn load(args: &InputArgs, how: How) -> Result<Loaded, Failure> {
    match (&args.contacts, &args.bag, &args.trigger_topic) {
        (Some(c), _, _) => load_cell(args, how, Source::Csv(c)),
        (None, Some(b), Some(t)) => load_cell(args, how, Source::Bag(b, t)),
        _ => load_recordings(args, how),
    }
}
