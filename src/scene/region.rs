//! `[[regions]]`: where the user needs the arm to be accurate (a box in the
//! base frame, or a list of tool poses). The calibration is judged there,
//! not only on the plates it was fitted to: the testbed's ground truth
//! scores each region as a laser tracker would, and the report predicts
//! each region's error from the fit's covariance.

use super::SceneError;
use super::raw::RawRegion;
use super::validate::Validator;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

/// Grid points along each axis of a box region. Default 4 (64 poses).
pub const DEFAULT_GRID: usize = 4;

/// The tool orientations a box is scored at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Orientations {
    /// As probed: the stated `tool_axis`, else the axis of the contact
    /// nearest each point (the default).
    AsProbed,
    /// Axes within this half-angle (rad) of `tool_axis`: it, and six about
    /// it at the half-angle; each reached one is a pose.
    Cone(f64),
    /// Any reachable: fourteen axes (a cube's six faces and eight
    /// corners); each reached one is a pose.
    Any,
}

/// What a region is made of.
#[derive(Debug, Clone, PartialEq)]
pub enum RegionShape {
    /// An axis-aligned box in the base frame, m, sampled on a grid of
    /// `grid` points an axis; `tool_axis` is the probe axis at each point
    /// (None: the axis of the contact nearest to it).
    Box {
        min: Point3<f64>,
        max: Point3<f64>,
        grid: usize,
        tool_axis: Option<Unit<Vector3<f64>>>,
        orientations: Orientations,
    },
    /// Tool (tip frame) poses in the base frame; the position and the tip
    /// frame's z axis are reached (the roll about it is left free).
    Poses(Vec<Isometry3<f64>>),
}

/// A region of the workspace where accuracy matters.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub name: String,
    pub shape: RegionShape,
    /// Declared by the user (false: the default box the pipeline made).
    pub declared: bool,
}

impl Region {
    /// The box around `points`, grown by `margin` m on every side.
    pub fn around(name: &str, points: &[Point3<f64>], margin: f64) -> Option<Region> {
        let first = points.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let m = Vector3::repeat(margin);
        Some(Region {
            name: name.into(),
            shape: RegionShape::Box {
                min: lo - m,
                max: hi + m,
                grid: DEFAULT_GRID,
                tool_axis: None,
                orientations: Orientations::AsProbed,
            },
            declared: false,
        })
    }
}

impl Validator<'_> {
    /// The `[[regions]]` tables in SI units, their numbers checked.
    /// Long: one check a key, in file order, each with the key it names.
    pub(super) fn regions(&self, raw: &[RawRegion]) -> Result<Vec<Region>, SceneError> {
        let mut out: Vec<Region> = Vec::with_capacity(raw.len());
        for (i, r) in raw.iter().enumerate() {
            let key = |k: &str| format!("regions[{i}] (`{}`).{k}", r.name);
            if r.name.is_empty() || r.name.contains(char::is_whitespace) {
                return Err(self.err(format!("regions[{i}].name"), "must be a non-empty word"));
            }
            if out.iter().any(|o| o.name == r.name) {
                return Err(self.err(
                    format!("regions[{i}].name"),
                    format!("`{}` is used twice", r.name),
                ));
            }
            let finite = |k: &str, v: &[f64]| {
                if v.iter().all(|x| x.is_finite()) {
                    Ok(())
                } else {
                    Err(self.err(key(k), "non-finite value"))
                }
            };
            let shape = match (&r.min_mm, &r.max_mm, &r.poses) {
                (Some(lo), Some(hi), None) => {
                    finite("min_mm", lo)?;
                    finite("max_mm", hi)?;
                    if lo.iter().zip(hi).any(|(a, b)| a > b) {
                        return Err(self.err(key("max_mm"), "must not be below min_mm on any axis"));
                    }
                    let grid = match r.grid {
                        None => DEFAULT_GRID,
                        Some(g) if (1..=20).contains(&g) => g as usize,
                        Some(g) => {
                            return Err(self.err(key("grid"), format!("{g}: expected 1 to 20")));
                        }
                    };
                    let tool_axis = match r.tool_axis {
                        None => None,
                        Some(a) => {
                            finite("tool_axis", &a)?;
                            let v = Vector3::from(a);
                            if v.norm() < 1e-9 {
                                return Err(self.err(key("tool_axis"), "must not be zero"));
                            }
                            Some(Unit::new_normalize(v))
                        }
                    };
                    let orientations = match (r.orientations.as_deref(), r.cone_deg) {
                        (None | Some("as_probed"), None) => Orientations::AsProbed,
                        (None, Some(c)) if tool_axis.is_some() && c > 0.0 && c <= 90.0 => {
                            Orientations::Cone(c.to_radians())
                        }
                        (None, Some(c)) => {
                            return Err(self.err(
                                key("cone_deg"),
                                format!(
                                    "{c}: a cone needs a tool_axis and a half-angle in (0, 90]"
                                ),
                            ));
                        }
                        (Some("any"), None) if tool_axis.is_none() => Orientations::Any,
                        (Some(o), _) => {
                            return Err(self.err(
                                key("orientations"),
                                format!("`{o}`: expected `as_probed` or `any` (`any` without tool_axis or cone_deg; a cone is tool_axis with cone_deg)"),
                            ));
                        }
                    };
                    RegionShape::Box {
                        min: Point3::from(Vector3::from(*lo) / 1e3),
                        max: Point3::from(Vector3::from(*hi) / 1e3),
                        grid,
                        tool_axis,
                        orientations,
                    }
                }
                (None, None, Some(poses)) => {
                    if r.grid.is_some()
                        || r.tool_axis.is_some()
                        || r.orientations.is_some()
                        || r.cone_deg.is_some()
                    {
                        return Err(self.err(
                            key("poses"),
                            "grid, tool_axis, orientations and cone_deg are for boxes",
                        ));
                    }
                    if poses.is_empty() {
                        return Err(self.err(key("poses"), "no poses"));
                    }
                    let mut v = Vec::with_capacity(poses.len());
                    for (k, p) in poses.iter().enumerate() {
                        finite(&format!("poses[{k}]"), &[p.xyz_mm, p.rpy_deg].concat())?;
                        let [a, b, c] = p.rpy_deg.map(f64::to_radians);
                        v.push(Isometry3::from_parts(
                            Translation3::from(Vector3::from(p.xyz_mm) / 1e3),
                            UnitQuaternion::from_euler_angles(a, b, c),
                        ));
                    }
                    RegionShape::Poses(v)
                }
                _ => {
                    return Err(self.err(
                        key("min_mm"),
                        "give a box (min_mm and max_mm) or a list of poses, not both or neither",
                    ));
                }
            };
            out.push(Region {
                name: r.name.clone(),
                shape,
                declared: true,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Region>, SceneError> {
        #[derive(serde::Deserialize)]
        struct Doc {
            regions: Vec<RawRegion>,
        }
        let d: Doc = toml::from_str(text).unwrap();
        Validator { src: "r.toml" }.regions(&d.regions)
    }

    #[test]
    fn a_box_and_a_pose_list_read_in_metres() {
        let r = parse(
            r#"
[[regions]]
name = "work"
min_mm = [300, -200, -100]
max_mm = [600, 200, 100]
grid = 3
[[regions]]
name = "fixture"
poses = [{ xyz_mm = [500, 0, 0], rpy_deg = [180, 0, 0] }]
"#,
        )
        .unwrap();
        match &r[0].shape {
            RegionShape::Box { min, max, grid, .. } => {
                assert!((min.x - 0.3).abs() < 1e-12 && (max.z - 0.1).abs() < 1e-12);
                assert_eq!(*grid, 3);
            }
            s => panic!("{s:?}"),
        }
        match &r[1].shape {
            RegionShape::Poses(p) => {
                assert!((p[0].translation.x - 0.5).abs() < 1e-12);
                let z = p[0].rotation * Vector3::z();
                assert!((z.z + 1.0).abs() < 1e-12, "{z}");
            }
            s => panic!("{s:?}"),
        }
        assert!(r.iter().all(|r| r.declared));
    }

    #[test]
    fn bad_regions_name_the_key() {
        for (text, key) in [
            ("name = \"a\"\nmin_mm = [0,0,0]", "min_mm"),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,-1,1]",
                "max_mm",
            ),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,1,1]\ngrid = 0",
                "grid",
            ),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,1,1]\ntool_axis = [0,0,0]",
                "tool_axis",
            ),
            ("name = \"a\"\nposes = []", "poses"),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,1,1]\ncone_deg = 20",
                "cone_deg",
            ),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,1,1]\norientations = \"some\"",
                "orientations",
            ),
            (
                "name = \"a\"\nmin_mm = [0,0,0]\nmax_mm = [1,1,1]\ntool_axis = [0,0,1]\norientations = \"any\"",
                "orientations",
            ),
            (
                "name = \"a b\"\nposes = [{ xyz_mm = [1,2,3] }]",
                "regions[0].name",
            ),
        ] {
            let e = parse(&format!("[[regions]]\n{text}\n"))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("r.toml: ") && e.contains(key), "{text}: {e}");
        }
    }

    #[test]
    fn a_box_states_its_orientations() {
        let r = parse(
            r#"
[[regions]]
name = "cone"
min_mm = [0, 0, 0]
max_mm = [1, 1, 1]
tool_axis = [0, 0, -1]
cone_deg = 30
[[regions]]
name = "any"
min_mm = [0, 0, 0]
max_mm = [1, 1, 1]
orientations = "any"
"#,
        )
        .unwrap();
        let o = |k: usize| match &r[k].shape {
            RegionShape::Box { orientations, .. } => *orientations,
            s => panic!("{s:?}"),
        };
        assert!(matches!(o(0), Orientations::Cone(h) if (h - 30f64.to_radians()).abs() < 1e-12));
        assert_eq!(o(1), Orientations::Any);
    }

    #[test]
    fn the_default_box_surrounds_the_points() {
        let pts = [Point3::new(0.1, 0.2, 0.3), Point3::new(0.4, -0.1, 0.3)];
        let r = Region::around("contacts", &pts, 0.05).unwrap();
        match r.shape {
            RegionShape::Box { min, max, .. } => {
                assert!((min - Point3::new(0.05, -0.15, 0.25)).norm() < 1e-12);
                assert!((max - Point3::new(0.45, 0.25, 0.35)).norm() < 1e-12);
            }
            s => panic!("{s:?}"),
        }
        assert!(!r.declared);
        assert!(Region::around("none", &[], 0.05).is_none());
    }
}
