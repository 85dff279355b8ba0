//! What the simulator hands a recording ([`Sink`]), written as messages:
//! joint states, poses, targets, contacts with their truth and the contact
//! groups' views, plate changes.

use super::*;

impl Sink for RecordingWriter {
    fn joint_state(&mut self, time_ns: u64, readings: &[f64]) -> Result<(), SinkError> {
        let time_ns = self.start.at(time_ns);
        let msg = RosJointState::new(time_ns, self.joint_names.clone(), readings.to_vec());
        self.write(JS, time_ns, &msg)
    }

    fn pose(&mut self, time_ns: u64, q: &[f64]) -> Result<(), SinkError> {
        let time_ns = self.start.at(time_ns);
        let msg = self.view.transforms(time_ns, q);
        self.write(TF_CH, time_ns, &msg)
    }

    fn target(
        &mut self,
        time_ns: u64,
        plate: usize,
        contact: &nalgebra::Point3<f64>,
        approach: &nalgebra::Vector3<f64>,
    ) -> Result<(), SinkError> {
        let time_ns = self.start.at(time_ns);
        let msg = self.view.target(time_ns, plate, contact, approach);
        self.write(TARGET_CH, time_ns, &msg)
    }

    fn contact(&mut self, c: &Contact, t: &TruthContact) -> Result<(), SinkError> {
        let (plate, role) = self.plates[c.plate].clone();
        let (c_ns, t_ns) = (self.start.at(c.time_ns), self.start.at(t.time_ns));
        let msg = ProbeContact {
            timestamp: Time::from_ns(c_ns),
            plate: plate.clone(),
            role,
            index: c.index as u32,
            joint_names: self.joint_names.clone(),
            joint_positions: c.readings.clone(),
            approach_direction: c.approach.into(),
        };
        self.write(CONTACT, c_ns, &msg)?;
        let truth = GroundTruthContact {
            timestamp: Time::from_ns(t_ns),
            plate,
            index: t.index as u32,
            joint_positions: t.joints.clone(),
            tip_center: t.tip_center.coords.into(),
            contact_point: t.contact_point.coords.into(),
            false_trigger_m: t.false_trigger,
        };
        self.write(TRUTH, t_ns, &truth)?;
        for (topic, msg) in self.view.contact(t_ns, c.plate, &t.tip_center) {
            match topic {
                ContactsTopic::Open => self.write(CONTACTS_CH, t_ns, &msg)?,
                ContactsTopic::Level(l) => {
                    self.levels[l].1 += 1;
                    self.send(self.levels[l], t_ns, &msg)?;
                }
            }
        }
        Ok(())
    }

    fn plates(&mut self, time_ns: u64, present: &[usize]) -> Result<(), SinkError> {
        let time_ns = self.start.at(time_ns);
        let msg = self.view.static_scene(time_ns, present);
        self.write(STATIC_CH, time_ns, &msg)
    }

    fn checkpoint(&mut self) -> Result<(), SinkError> {
        self.mcap.flush()?;
        Ok(())
    }
}
