//! The records a recording is assembled from, collected in file order by
//! whichever way the file is read (its indexes or a linear scan).

use std::collections::{BTreeMap, HashMap};

use mcap::records::Record;

use super::schema::*;

/// The records a recording is assembled from.
pub struct Parts {
    pub meta: HashMap<String, BTreeMap<String, String>>,
    pub attachments: HashMap<String, Vec<u8>>,
    pub topics: HashMap<u16, String>,
    pub contacts: Vec<ProbeContact>,
    pub truth: Vec<GroundTruthContact>,
    /// (time ns, positions), either message shape.
    pub joint_states: Vec<(u64, Vec<f64>)>,
    pub truncated: Option<String>,
}

impl Parts {
    pub fn new() -> Parts {
        Parts {
            meta: HashMap::new(),
            attachments: HashMap::new(),
            topics: HashMap::new(),
            contacts: Vec::new(),
            truth: Vec::new(),
            joint_states: Vec::new(),
            truncated: None,
        }
    }

    /// Takes one record in; a message that does not parse is an error.
    pub fn take(&mut self, rec: Record<'_>) -> Result<(), String> {
        match rec {
            Record::Channel(c) => {
                self.topics.insert(c.id, c.topic.clone());
            }
            Record::Message { header, data } => {
                let topic = self
                    .topics
                    .get(&header.channel_id)
                    .map(String::as_str)
                    .unwrap_or("");
                let n = header.sequence;
                let parse_err = |e: serde_json::Error| format!("{topic} message {n}: {e}");
                match topic {
                    JOINT_STATES => self
                        .joint_states
                        .push(parse_joint_state(&data).map_err(parse_err)?),
                    PROBE_CONTACT => self
                        .contacts
                        .push(serde_json::from_slice(&data).map_err(parse_err)?),
                    GROUND_TRUTH_CONTACT => self
                        .truth
                        .push(serde_json::from_slice(&data).map_err(parse_err)?),
                    _ => {}
                }
            }
            Record::Metadata(m) => {
                self.meta.insert(m.name.clone(), m.metadata);
            }
            Record::Attachment { header, data, .. } => {
                self.attachments.insert(header.name, data.into_owned());
            }
            _ => {}
        }
        Ok(())
    }
}
