//! The `[[plates]]` tables: names, roles, sizes and placements (a plate
//! may be placed relative to another, resolved in any order, cycles refused).

use std::collections::HashMap;

use nalgebra::{Isometry3, Vector3};

use super::raw::RawPlate;
use super::validate::Validator;
use super::*;

impl Validator<'_> {
    /// `raw`: the `[[plates]]`, then from `fixed` on the `[[placements]]`
    /// (named apart in errors), which may be placed relative to plates.
    pub(super) fn plates(
        &self,
        raw: &[RawPlate],
        fixed: usize,
    ) -> Result<Vec<PlateSpec>, SceneError> {
        if fixed == 0 {
            return Err(self.err("plates", "no plates"));
        }
        let mut index = HashMap::new();
        for (i, p) in raw.iter().enumerate() {
            let key = format!("{}.name", slot(i, fixed));
            if p.name.is_empty() || p.name.contains(char::is_whitespace) {
                return Err(self.err(key, "must be a non-empty word"));
            }
            if index.insert(p.name.as_str(), i).is_some() {
                return Err(self.err(key, format!("`{}` is used twice", p.name)));
            }
        }
        // Resolve placements, following `relative_to` chains (loops are errors).
        let mut poses: Vec<Option<Isometry3<f64>>> = vec![None; raw.len()];
        for i in 0..raw.len() {
            self.resolve_pose((raw, fixed), &index, i, &mut poses, 0)?;
        }
        let mut plates = Vec::with_capacity(raw.len());
        for (i, p) in raw.iter().enumerate() {
            let key = |k: &str| format!("{} (`{}`).{k}", slot(i, fixed), p.name);
            let role = Role::parse(&p.role).map_err(|m| self.err(key("role"), m))?;
            if p.points == 0 {
                return Err(self.err(key("points"), "must be at least 1"));
            }
            for (k, v) in p.size_mm.iter().enumerate() {
                self.num(
                    &key(&format!("size_mm[{k}]")),
                    Some(*v),
                    0.0,
                    0.0,
                    1e5,
                    true,
                )?;
            }
            let size = [p.size_mm[0] / 1e3, p.size_mm[1] / 1e3];
            let mut targets = Vec::with_capacity(p.targets_mm.len());
            for (k, t) in p.targets_mm.iter().enumerate() {
                let mut at = [0.0; 2];
                for (a, v) in t.iter().enumerate() {
                    let half = p.size_mm[a] / 2.0;
                    let k = key(&format!("targets_mm[{k}][{a}]"));
                    at[a] = self.num(&k, Some(*v), 0.0, -half, half, false)? / 1e3;
                }
                targets.push(at);
            }
            plates.push(PlateSpec {
                name: p.name.clone(),
                role,
                points: p.points as usize,
                size,
                pose: poses[i].expect("resolved above"),
                targets,
                target_axes: self.target_axes(p, &key)?,
                target_joints: self.target_joints(p, &key)?,
            });
        }
        if !plates[..fixed].iter().any(|p| p.role == Role::Calibration) {
            return Err(self.err("plates", "no plate has role = \"calibration\""));
        }
        Ok(plates)
    }

    /// `[[plates]]`, `[[placements]]` (which may be placed relative to
    /// plates) and `[plan] plates`, the count of placements to fill.
    pub(super) fn plates_and_placements(
        &self,
        raw: &[RawPlate],
        placements: &[super::raw::RawPlacement],
        plan: Option<&super::raw::RawPlan>,
    ) -> Result<(Vec<PlateSpec>, Vec<PlateSpec>, usize), SceneError> {
        let fixed = raw.len();
        let all: Vec<_> = raw
            .iter()
            .cloned()
            .chain(placements.iter().map(|p| p.plate()))
            .collect();
        let mut plates = self.plates(&all, fixed)?;
        let placements = plates.split_off(fixed);
        let count = match plan {
            None => placements.len().min(1),
            Some(p) if p.plates > placements.len() => {
                return Err(self.err(
                    "plan.plates",
                    format!("{} plates for {} placements", p.plates, placements.len()),
                ));
            }
            Some(p) => p.plates,
        };
        Ok((plates, placements, count))
    }

    /// `target_axes`: one unit vector a target, into the plate.
    fn target_axes(
        &self,
        p: &RawPlate,
        key: &dyn Fn(&str) -> String,
    ) -> Result<Vec<Vector3<f64>>, SceneError> {
        if !p.target_axes.is_empty() && p.target_axes.len() != p.targets_mm.len() {
            return Err(self.err(
                key("target_axes"),
                format!(
                    "{} axes for {} targets_mm",
                    p.target_axes.len(),
                    p.targets_mm.len()
                ),
            ));
        }
        p.target_axes
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let v = Vector3::from(*a);
                match v.try_normalize(1e-9) {
                    Some(u) if v.iter().all(|x| x.is_finite()) && u.z < 0.0 => Ok(u),
                    _ => Err(self.err(
                        key(&format!("target_axes[{k}]")),
                        "must be a finite vector into the plate (z < 0)",
                    )),
                }
            })
            .collect()
    }

    /// `target_joints`: one finite configuration a target (its length is
    /// checked against the robot when it loads).
    fn target_joints(
        &self,
        p: &RawPlate,
        key: &dyn Fn(&str) -> String,
    ) -> Result<Vec<Vec<f64>>, SceneError> {
        if !p.target_joints.is_empty() && p.target_joints.len() != p.targets_mm.len() {
            return Err(self.err(
                key("target_joints"),
                format!(
                    "{} configurations for {} targets_mm",
                    p.target_joints.len(),
                    p.targets_mm.len()
                ),
            ));
        }
        if let Some(k) = p
            .target_joints
            .iter()
            .position(|q| q.iter().any(|v| !v.is_finite()))
        {
            return Err(self.err(key(&format!("target_joints[{k}]")), "non-finite value"));
        }
        Ok(p.target_joints.clone())
    }

    fn resolve_pose(
        &self,
        (raw, fixed): (&[RawPlate], usize),
        index: &HashMap<&str, usize>,
        i: usize,
        poses: &mut [Option<Isometry3<f64>>],
        depth: usize,
    ) -> Result<Isometry3<f64>, SceneError> {
        if let Some(p) = poses[i] {
            return Ok(p);
        }
        let p = &raw[i];
        let key = |k: &str| format!("{} (`{}`).{k}", slot(i, fixed), p.name);
        if depth > raw.len() {
            return Err(self.err(
                key("relative_to"),
                "placements refer to each other in a loop",
            ));
        }
        for (k, v) in p.rotation_deg.iter().enumerate() {
            self.num(
                &key(&format!("rotation_deg[{k}]")),
                Some(*v),
                0.0,
                -360.0,
                360.0,
                false,
            )?;
        }
        for (k, v) in p.translation_mm.iter().enumerate() {
            self.num(
                &key(&format!("translation_mm[{k}]")),
                Some(*v),
                0.0,
                -1e5,
                1e5,
                false,
            )?;
        }
        let rel = relative_pose(
            p.rotation_deg[0].to_radians(),
            p.rotation_deg[1].to_radians(),
            Vector3::from(p.translation_mm) / 1e3,
        );
        let pose = match &p.relative_to {
            None => rel,
            Some(parent) => {
                let &j = index.get(parent.as_str()).ok_or_else(|| {
                    self.err(key("relative_to"), format!("no plate named `{parent}`"))
                })?;
                self.resolve_pose((raw, fixed), index, j, poses, depth + 1)? * rel
            }
        };
        poses[i] = Some(pose);
        Ok(pose)
    }
}

/// An entry's name in errors: `plates[i]`, or `placements[i]` past `fixed`.
fn slot(i: usize, fixed: usize) -> String {
    if i < fixed {
        format!("plates[{i}]")
    } else {
        format!("placements[{}]", i - fixed)
    }
}
