//! Raw scene → typed scene: ranges, units, names and placements checked,
//! every error naming the file and the key.

use std::path::Path;

use nalgebra::{Isometry3, Vector3};

use super::raw::{self, RawScene};
use super::*;

pub(super) fn syntax_error(src: &str, text: &str, e: &toml::de::Error) -> SceneError {
    let (line, column) = match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            (line, column)
        }
        None => (0, 0),
    };
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    SceneError::Syntax {
        src: src.into(),
        line,
        column,
        message,
    }
}

pub(super) struct Validator<'a> {
    pub(super) src: &'a str,
}

impl Validator<'_> {
    pub(super) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            src: self.src.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    /// A finite number within [lo, hi] (or > lo when `open`), or its default.
    pub(super) fn num(
        &self,
        key: &str,
        v: Option<f64>,
        default: f64,
        lo: f64,
        hi: f64,
        open: bool,
    ) -> Result<f64, SceneError> {
        let x = v.unwrap_or(default);
        let ok = x.is_finite() && x <= hi && if open { x > lo } else { x >= lo };
        if ok {
            Ok(x)
        } else {
            let range = if open {
                format!("> {lo}")
            } else {
                format!(">= {lo}")
            };
            Err(self.err(
                key,
                format!("{x} is out of range (must be finite, {range}, <= {hi})"),
            ))
        }
    }

    /// The `[noise]` table: a paper type or ± µrad, and roughness ± µm.
    pub(super) fn noise(&self, n: &raw::RawNoise) -> Result<Noise, SceneError> {
        let joint = match (&n.kind, n.joint_urad) {
            (Some(_), Some(_)) => {
                return Err(self.err("noise", "give `type` or `joint_urad`, not both"));
            }
            (Some(t), None) => NoiseType::parse(t)
                .ok_or_else(|| self.err("noise.type", format!("`{t}`: expected I, II or III")))?
                .joint_rad(),
            (None, v) => self.num("noise.joint_urad", v, 50.0, 0.0, 1e6, false)? / 1e6,
        };
        let stated = |key: &str, v: Option<f64>, hi: f64| -> Result<Option<f64>, SceneError> {
            v.map(|x| self.num(key, Some(x), 0.0, 0.0, hi, false).map(|x| x / 1e6))
                .transpose()
        };
        Ok(Noise {
            joint,
            roughness: self.num("noise.roughness_um", n.roughness_um, 10.0, 0.0, 1e4, false)? / 1e6,
            stated_joint: stated("noise.stated_joint_urad", n.stated_joint_urad, 1e6)?,
            stated_roughness: stated("noise.stated_roughness_um", n.stated_roughness_um, 1e4)?,
            counts_per_rev: Noise::counts(n.counts_per_rev)
                .map_err(|m| self.err("noise.counts_per_rev", m))?,
        })
    }

    /// Long: one check a key of the scene, in file order, two or three lines each.
    pub(super) fn scene(
        &self,
        mut raw: RawScene,
        text: &str,
        path: &Path,
    ) -> Result<Scene, SceneError> {
        self.preset(&mut raw)?;
        let name = raw.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("scene".into(), |s| s.to_string_lossy().into_owned())
        });
        let _ = raw.description;
        let layout = match raw.layout.as_deref() {
            None | Some("sequential") => Layout::Sequential,
            Some("simultaneous") => Layout::Simultaneous,
            Some(other) => {
                return Err(self.err(
                    "layout",
                    format!("`{other}`: expected `sequential` or `simultaneous`"),
                ));
            }
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let robot = RobotSpec {
            urdf: dir.join(&raw.robot.urdf),
            base_link: raw.robot.base_link.unwrap_or_else(|| "base_link".into()),
            tip_link: raw.robot.tip_link.unwrap_or_else(|| "probe_tip".into()),
            home: match raw.robot.home {
                Some(h) if h.iter().any(|v| !v.is_finite()) => {
                    return Err(self.err("robot.home", "non-finite value"));
                }
                h => h,
            },
            packages: raw
                .robot
                .package_paths
                .iter()
                .map(|(k, v)| (k.clone(), dir.join(v)))
                .collect(),
        };
        let probe = raw.probe.as_ref().map(|p| self.probe(p)).transpose()?;
        let noise = self.noise(&raw.noise)?;
        let p = &raw.perturbation;
        let perturbation = Perturbation {
            robot: PerturbationBounds {
                length: self.num(
                    "perturbation.length_mm",
                    p.length_mm,
                    1.0,
                    0.0,
                    100.0,
                    false,
                )? / 1e3,
                angle: self
                    .num("perturbation.angle_deg", p.angle_deg, 0.1, 0.0, 10.0, false)?
                    .to_radians(),
            },
            plate_position: self.num(
                "perturbation.plate_position_mm",
                p.plate_position_mm,
                0.0,
                0.0,
                100.0,
                false,
            )? / 1e3,
            plate_angle: self
                .num(
                    "perturbation.plate_angle_deg",
                    p.plate_angle_deg,
                    0.0,
                    0.0,
                    10.0,
                    false,
                )?
                .to_radians(),
            stated: None,
        };
        let perturbation = Perturbation {
            stated: match (p.stated_length_mm, p.stated_angle_deg) {
                (None, None) => None,
                (l, a) => Some(PerturbationBounds {
                    length: self.num(
                        "perturbation.stated_length_mm",
                        l,
                        perturbation.robot.length * 1e3,
                        0.0,
                        100.0,
                        true,
                    )? / 1e3,
                    angle: self
                        .num(
                            "perturbation.stated_angle_deg",
                            a,
                            perturbation.robot.angle.to_degrees(),
                            0.0,
                            10.0,
                            true,
                        )?
                        .to_radians(),
                }),
            },
            ..perturbation
        };
        let probing = self.probing(&raw.probing)?;
        let s = &raw.surface;
        let surface = Surface {
            grid: self.num("surface.grid_mm", s.grid_mm, 5.0, 0.0, 1000.0, true)? / 1e3,
            thickness: self.num(
                "surface.thickness_mm",
                s.thickness_mm,
                20.0,
                0.0,
                1000.0,
                true,
            )? / 1e3,
            bow: self.num("surface.bow_um", s.bow_um, 0.0, 0.0, 1e5, false)? / 1e6,
            sag: self.num("surface.sag_um", s.sag_um, 0.0, 0.0, 1e5, false)? / 1e6,
        };
        if probing.back_off <= 2.0 * noise.roughness {
            return Err(self.err("probing.back_off_mm", "must exceed twice the roughness"));
        }
        let (plates, placements, plan_plates) =
            self.plates_and_placements(&raw.plates, &raw.placements, raw.plan.as_ref())?;
        let regions = self.regions(&raw.regions)?;
        let sessions = self.sessions(&raw.sessions, &plates)?;
        let compliance = self.compliance_of(raw.compliance.as_ref(), &sessions)?;
        Ok(Scene {
            name,
            path: path.to_path_buf(),
            text: text.to_string(),
            seed: raw.seed,
            layout,
            robot,
            noise,
            perturbation,
            probing,
            surface,
            plates,
            placements,
            plan_plates,
            probe,
            regions,
            sessions,
            session: 0,
            compliance,
            trigger: self.trigger(raw.trigger.as_ref())?,
            backlash: self.backlash(raw.backlash.as_ref())?,
            heat: self.heat(raw.heat.as_ref())?,
        })
    }

    /// `[probe]` in SI units, its numbers checked.
    pub(super) fn probe(&self, p: &raw::RawProbe) -> Result<ProbeSpec, SceneError> {
        let all = [
            &p.xyz_mm[..],
            &p.rpy_deg[..],
            &[p.length_mm, p.ball_radius_mm],
        ]
        .concat();
        if all.iter().any(|v| !v.is_finite()) {
            return Err(self.err("probe", "non-finite value"));
        }
        let [r, pi, y] = p.rpy_deg.map(f64::to_radians);
        let spec = ProbeSpec {
            parent_link: p.parent_link.clone(),
            mount: Isometry3::from_parts(
                nalgebra::Translation3::from(Vector3::from(p.xyz_mm) / 1e3),
                nalgebra::UnitQuaternion::from_euler_angles(r, pi, y),
            ),
            length: p.length_mm / 1e3,
            ball_radius: p.ball_radius_mm / 1e3,
        };
        spec.check().map_err(|m| self.err("probe", m))?;
        Ok(spec)
    }

    /// Long: one check a key of `[probing]`, in file order, two or three lines each.
    fn probing(&self, p: &raw::RawProbing) -> Result<Probing, SceneError> {
        let tool_axis = match p.tool_axis.as_deref() {
            None | Some("normal") => ToolAxis::Normal,
            Some("free") => ToolAxis::Free,
            Some(o) => {
                return Err(self.err(
                    "probing.tool_axis",
                    format!("`{o}`: expected `normal` or `free`"),
                ));
            }
        };
        let standoff = self.num(
            "probing.standoff_mm",
            p.standoff_mm,
            10.0,
            0.0,
            1000.0,
            true,
        )? / 1e3;
        let transit = self.num("probing.transit_mm", p.transit_mm, 60.0, 0.0, 1000.0, true)? / 1e3;
        let max_travel = self.num(
            "probing.max_travel_mm",
            p.max_travel_mm,
            30.0,
            0.0,
            1000.0,
            true,
        )? / 1e3;
        if transit < standoff {
            return Err(self.err("probing.transit_mm", "must be at least probing.standoff_mm"));
        }
        if max_travel <= standoff {
            return Err(self.err("probing.max_travel_mm", "must exceed probing.standoff_mm"));
        }
        let outlier_max =
            self.num("probing.outlier_mm", p.outlier_mm, 5.0, 0.0, 1000.0, false)? / 1e3;
        let outlier_min = self.num(
            "probing.outlier_min_mm",
            p.outlier_min_mm,
            0.0,
            0.0,
            1000.0,
            false,
        )? / 1e3;
        if outlier_min > outlier_max {
            return Err(self.err(
                "probing.outlier_min_mm",
                "must not exceed probing.outlier_mm",
            ));
        }
        let rate = self.num("probing.rate_hz", p.rate_hz, 1000.0, 1.0, 1e5, false)?;
        let joint_states_rate = self.num(
            "probing.joint_states_hz",
            p.joint_states_hz,
            100.0,
            0.0,
            rate,
            true,
        )?;
        Ok(Probing {
            rate,
            standoff,
            transit,
            back_off: self.num("probing.back_off_mm", p.back_off_mm, 1.0, 0.0, 100.0, true)? / 1e3,
            max_travel,
            fast: self.num("probing.fast_mm_s", p.fast_mm_s, 50.0, 0.0, 1e4, true)? / 1e3,
            slow: self.num("probing.slow_mm_s", p.slow_mm_s, 5.0, 0.0, 1e4, true)? / 1e3,
            rapid: self.num("probing.rapid_mm_s", p.rapid_mm_s, 200.0, 0.0, 1e4, true)? / 1e3,
            tilt: self
                .num("probing.tilt_deg", p.tilt_deg, 30.0, 0.0, 80.0, false)?
                .to_radians(),
            tool_axis,
            joint_speed_scale: self.num(
                "probing.joint_speed_scale",
                p.joint_speed_scale,
                1.0,
                0.0,
                1.0,
                true,
            )?,
            joint_accel_time: self.num(
                "probing.joint_accel_time_s",
                p.joint_accel_time_s,
                0.3,
                0.0,
                100.0,
                true,
            )?,
            joint_states_rate,
            max_candidates: p.max_candidates.unwrap_or(10).max(1) as usize,
            outlier_fraction: self.num(
                "probing.outlier_fraction",
                p.outlier_fraction,
                0.0,
                0.0,
                1.0,
                false,
            )?,
            outlier_min,
            outlier_max,
            pattern: match p.pattern.as_deref() {
                None | Some("random") => Pattern::Random,
                Some("grid") => Pattern::Grid,
                Some(o) => {
                    return Err(self.err(
                        "probing.pattern",
                        format!("`{o}`: expected `random` or `grid`"),
                    ));
                }
            },
            roll: match p.roll.as_deref() {
                None | Some("random") => Roll::Random,
                Some("fixed") => Roll::Fixed,
                Some(o) => {
                    return Err(self.err(
                        "probing.roll",
                        format!("`{o}`: expected `random` or `fixed`"),
                    ));
                }
            },
        })
    }
}
