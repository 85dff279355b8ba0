//! Sessions and compliance: what makes two recordings of one cell disagree.
//! A scene may declare `[[sessions]]`, each one recording of the same cell
//! (the same actual robot, plates and relief) on another day: a plate may
//! have moved (`moves`, where it really is, in its own frame; the nominal
//! plate the controller and the calibration know stays where it was), and
//! the tool may carry another payload. `[compliance]` gives the actual
//! arm's joints a torsional stiffness, so gravity on the payload and on the
//! links (their URDF inertials) deflects them: the encoders read the motor
//! side, the arm is where the torques put it.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::raw::{RawCompliance, RawSession};
use super::validate::Validator;
use super::{PlateSpec, SceneError};

/// A plate where it really is in one session, relative to where it was.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateMove {
    /// Index into the scene's plates.
    pub plate: usize,
    /// Applied in the plate's frame: shift (m) after tilts about its x, then y.
    pub pose: Isometry3<f64>,
}

/// A point mass carried by the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// kg.
    pub mass: f64,
    /// Centre of mass in the tip link frame, m.
    pub com: Vector3<f64>,
}

/// One recording session of the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    pub name: String,
    pub moves: Vec<PlateMove>,
    /// Replaces the `[compliance]` payload in this session.
    pub payload: Option<Payload>,
    /// Replaces `[probing] slow_mm_s` (the touch speed) in this session, m/s.
    pub touch_speed: Option<f64>,
    /// Replaces `[trigger] force_n` in this session, N (another probe, or
    /// its spring set harder).
    pub trigger_force: Option<f64>,
}

/// The actual arm's joint compliance.
#[derive(Debug, Clone, PartialEq)]
pub struct Compliance {
    /// Torsional stiffness of each movable joint, N·m/rad (checked against
    /// the robot when it is loaded; infinite for a prismatic joint).
    pub stiffness: Vec<f64>,
    /// The payload of sessions that do not name their own.
    pub payload: Payload,
}

impl Validator<'_> {
    pub(super) fn payload(
        &self,
        key: &str,
        kg: Option<f64>,
        com_mm: Option<[f64; 3]>,
    ) -> Result<Option<Payload>, SceneError> {
        let Some(kg) = kg else {
            if com_mm.is_some() {
                return Err(self.err(format!("{key}payload_com_mm"), "needs payload_kg"));
            }
            return Ok(None);
        };
        let mass = self.num(&format!("{key}payload_kg"), Some(kg), 0.0, 0.0, 1e3, false)?;
        let com = com_mm.unwrap_or_default();
        if com.iter().any(|v| !v.is_finite()) {
            return Err(self.err(format!("{key}payload_com_mm"), "non-finite value"));
        }
        Ok(Some(Payload {
            mass,
            com: Vector3::from(com) / 1e3,
        }))
    }

    /// `[[sessions]]`, plates named by `plates`.
    pub(super) fn sessions(
        &self,
        raw: &[RawSession],
        plates: &[PlateSpec],
    ) -> Result<Vec<Session>, SceneError> {
        let mut out: Vec<Session> = Vec::with_capacity(raw.len());
        for (i, s) in raw.iter().enumerate() {
            let key = |k: &str| format!("sessions[{i}] (`{}`).{k}", s.name);
            if s.name.is_empty() || s.name.contains(|c: char| c.is_whitespace() || c == '@') {
                return Err(self.err(
                    format!("sessions[{i}].name"),
                    "must be a non-empty word without `@`",
                ));
            }
            if out.iter().any(|o| o.name == s.name) {
                return Err(self.err(
                    format!("sessions[{i}].name"),
                    format!("`{}` is used twice", s.name),
                ));
            }
            let mut moves = Vec::with_capacity(s.moves.len());
            for (k, m) in s.moves.iter().enumerate() {
                let mk = key(&format!("moves[{k}]"));
                let plate = plates
                    .iter()
                    .position(|p| p.name == m.plate)
                    .ok_or_else(|| {
                        self.err(
                            format!("{mk}.plate"),
                            format!("no plate named `{}`", m.plate),
                        )
                    })?;
                let v: Vec<f64> = m.shift_mm.iter().chain(&m.tilt_mrad).copied().collect();
                if v.iter().any(|x| !x.is_finite() || x.abs() > 1e3) {
                    return Err(self.err(mk, "shift_mm and tilt_mrad must be finite, within ±1000"));
                }
                let tilt =
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), m.tilt_mrad[0] / 1e3)
                        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), m.tilt_mrad[1] / 1e3);
                moves.push(PlateMove {
                    plate,
                    pose: Isometry3::from_parts(
                        Translation3::from(Vector3::from(m.shift_mm) / 1e3),
                        tilt,
                    ),
                });
            }
            out.push(Session {
                name: s.name.clone(),
                moves,
                payload: self.payload(&key(""), s.payload_kg, s.payload_com_mm)?,
                touch_speed: s
                    .touch_speed_mm_s
                    .map(|v| self.num(&key("touch_speed_mm_s"), Some(v), 0.0, 0.0, 1e4, true))
                    .transpose()?
                    .map(|v| v / 1e3),
                trigger_force: s
                    .trigger_force_n
                    .map(|v| self.num(&key("trigger_force_n"), Some(v), 0.0, 0.0, 1e3, false))
                    .transpose()?,
            });
        }
        Ok(out)
    }

    /// `[compliance]` if declared; a session's payload needs it.
    pub(super) fn compliance_of(
        &self,
        raw: Option<&RawCompliance>,
        sessions: &[Session],
    ) -> Result<Option<Compliance>, SceneError> {
        let compliance = raw.map(|c| self.compliance(c)).transpose()?;
        if compliance.is_none()
            && let Some(i) = sessions.iter().position(|s| s.payload.is_some())
        {
            return Err(self.err(
                format!("sessions[{i}].payload_kg"),
                "a payload deflects the arm only through [compliance]: declare it",
            ));
        }
        Ok(compliance)
    }

    /// `[compliance]`: stiffness in N·m/rad (length checked with the robot).
    pub(super) fn compliance(&self, raw: &RawCompliance) -> Result<Compliance, SceneError> {
        let k = raw
            .stiffness_knm_rad
            .as_ref()
            .ok_or_else(|| self.err("compliance.stiffness_knm_rad", "required"))?;
        let mut stiffness = Vec::with_capacity(k.len());
        for (i, v) in k.iter().enumerate() {
            stiffness.push(
                self.num(
                    &format!("compliance.stiffness_knm_rad[{i}]"),
                    Some(*v),
                    0.0,
                    0.0,
                    1e9,
                    false,
                )? * 1e3,
            );
        }
        let payload = self
            .payload("compliance.", raw.payload_kg, raw.payload_com_mm)?
            .unwrap_or(Payload {
                mass: 0.0,
                com: Vector3::zeros(),
            });
        Ok(Compliance { stiffness, payload })
    }
}

impl super::Scene {
    /// The session this scene runs, if it declares any.
    pub fn active_session(&self) -> Option<&Session> {
        self.sessions.get(self.session)
    }

    /// Runs session `name` from now on; an error names the sessions there are.
    pub fn select_session(&mut self, name: &str) -> Result<(), SceneError> {
        match self.sessions.iter().position(|s| s.name == name) {
            Some(k) => {
                self.session = k;
                Ok(())
            }
            None => Err(SceneError::Invalid {
                src: self.path.display().to_string(),
                key: "sessions".into(),
                message: if self.sessions.is_empty() {
                    format!("no session `{name}`: the scene declares no [[sessions]]")
                } else {
                    format!(
                        "no session `{name}` (the scene has {})",
                        self.sessions
                            .iter()
                            .map(|s| format!("`{}`", s.name))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
            }),
        }
    }

    /// `[probing]` as the active session runs it (its own touch speed).
    pub fn probing_now(&self) -> super::Probing {
        let mut p = self.probing.clone();
        if let Some(v) = self.active_session().and_then(|s| s.touch_speed) {
            p.slow = v;
        }
        p
    }

    /// `[trigger]` as the active session runs it (its own trigger force).
    pub fn trigger_now(&self) -> super::Trigger {
        let mut t = self.trigger;
        if let Some(f) = self.active_session().and_then(|s| s.trigger_force) {
            t.force = f;
        }
        t
    }

    /// Whether a run states its touch speed (`run.touch_speed_m_s`): when a
    /// latch, a pretravel or a session's own speed makes it matter.
    pub fn states_touch_speed(&self) -> bool {
        self.trigger.is_late()
            || self.trigger.has_pretravel()
            || self
                .active_session()
                .is_some_and(|s| s.touch_speed.is_some())
    }

    /// The payload the tool carries in the active session (with `[compliance]`).
    pub fn payload(&self) -> Option<Payload> {
        let c = self.compliance.as_ref()?;
        Some(
            self.active_session()
                .and_then(|s| s.payload)
                .unwrap_or(c.payload),
        )
    }
}
