//! `planecal export`: a recording's observed data as a real cell's files.

use anyhow::anyhow;

use super::Failure;
use super::model::write_atomic;
use crate::cli::ExportArgs;
use planecal::recording::{Recording, export};
use planecal::scene::Scene;
use std::path::Path;

/// Returns the files written.
pub fn run(args: &ExportArgs) -> Result<Vec<std::path::PathBuf>, Failure> {
    let rec = Recording::read(&args.recording).map_err(|e| Failure::Input(e.into()))?;
    if let Some(why) = &rec.info.truncated {
        return Err(Failure::Input(anyhow!(
            "{}: truncated ({why}): export needs a complete recording",
            args.recording.display()
        )));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::Run(anyhow!("{}: cannot create: {e}", args.out.display())))?;
    let obs = &rec.observed;
    // The scene's declared regions (its text is in the recording).
    let scene = Scene::from_str(&rec.info.scene_text, Path::new(&rec.info.scene_path)).ok();
    let regions = scene.map(|s| s.regions).unwrap_or_default();
    let files = [
        (
            "contacts.csv",
            export::contacts_csv(obs, rec.info.session.as_deref()),
        ),
        ("plates.toml", export::plates_toml(obs, &regions)),
        ("robot.urdf", obs.nominal_urdf.clone()),
    ];
    let mut wrote = Vec::new();
    for (name, text) in files {
        let p = args.out.join(name);
        write_atomic(&p, text.as_bytes())?;
        wrote.push(p);
    }
    Ok(wrote)
}
