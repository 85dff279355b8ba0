//! Scene files the planning commands write: the input scene's text as a
//! TOML table, edited, with its URDF path made absolute when written in
//! another folder (comments are not kept; a header line says where from).

use std::path::Path;

use anyhow::anyhow;

use super::{Failure, model};

/// What to write: the name's suffix, `[[plates]]` to add (TOML text), and
/// the header's words for what the file holds.
pub struct Edit<'a> {
    pub suffix: &'a str,
    pub plates: &'a str,
    pub what: &'a str,
}

/// Writes `scene` to `out` as `e` says, `edit` applied to the table last.
pub fn write(
    scene: &Path,
    out: &Path,
    e: &Edit,
    edit: impl FnOnce(toml::Table) -> toml::Table,
) -> Result<(), Failure> {
    let (plates, what) = (e.plates, e.what);
    let err = |m: String| Failure::Run(anyhow!("{}: {m}", out.display()));
    let text = std::fs::read_to_string(scene).map_err(|e| err(e.to_string()))?;
    let mut t: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err(e.to_string()))?;
    let name = t.get("name").and_then(|v| v.as_str()).unwrap_or("scene");
    t.insert("name".into(), format!("{name}{}", e.suffix).into());
    let dir = |p: &Path| p.parent().and_then(|d| std::fs::canonicalize(d).ok());
    if let Some(urdf) = t
        .get_mut("robot")
        .and_then(|r| r.get_mut("urdf"))
        .filter(|_| dir(scene) != dir(out))
    {
        let from = scene
            .parent()
            .unwrap_or(Path::new("."))
            .join(urdf.as_str().unwrap_or(""));
        let abs =
            std::fs::canonicalize(&from).map_err(|e| err(format!("{}: {e}", from.display())))?;
        *urdf = abs.display().to_string().into();
    }
    let extra: toml::Table = plates
        .parse()
        .map_err(|e: toml::de::Error| err(e.to_string()))?;
    let added = extra
        .get("plates")
        .and_then(|v| v.as_array())
        .cloned()
        .unwrap_or_default();
    match t
        .entry("plates")
        .or_insert_with(|| toml::Value::Array(vec![]))
    {
        toml::Value::Array(a) => a.extend(added),
        _ => return Err(err("`plates` is not an array of tables".into())),
    }
    let t = edit(t);
    let body = toml::to_string(&t).map_err(|e| err(e.to_string()))?;
    let head = format!("# {} with {what}.\n", scene.display());
    model::write_atomic(out, (head + &body).as_bytes())
}
