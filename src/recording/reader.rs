//! MCAP reader. A finished file is read through its summary's indexes:
//! only the chunks and messages of the channels asked for are decoded. A
//! file without them (a killed run, a damaged one) is read record by
//! record, so a truncated file still yields every complete chunk; what was
//! lost is reported, not hidden.

use std::path::Path;

use mcap::records::Record;

use super::RecordingError;
use super::parts::Parts;
use super::recorded::Recording;
use super::records::Records;
use super::schema::*;

/// What to read of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Everything, the joint-state stream included.
    All,
    /// Without the joint-state stream (`Observed::joint_states` empty):
    /// what identification and verification use.
    Contacts,
}

impl Scope {
    /// The message topics read.
    fn topics(self) -> &'static [&'static str] {
        match self {
            Scope::All => &[JOINT_STATES, PROBE_CONTACT, GROUND_TRUTH_CONTACT],
            Scope::Contacts => &[PROBE_CONTACT, GROUND_TRUTH_CONTACT],
        }
    }
}

impl Recording {
    /// Reads a recording; a truncated file gives its complete part.
    pub fn read(path: &Path) -> Result<Recording, RecordingError> {
        Recording::read_scope(path, Scope::All)
    }

    /// [`Recording::read`] of what `scope` asks for.
    pub fn read_scope(path: &Path, scope: Scope) -> Result<Recording, RecordingError> {
        let src = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| RecordingError::Read {
            path: src.clone(),
            message: e.to_string(),
        })?;
        Recording::from_bytes_scope(&bytes, &src, scope)
    }

    pub fn from_bytes(bytes: &[u8], src: &str) -> Result<Recording, RecordingError> {
        Recording::from_bytes_scope(bytes, src, Scope::All)
    }

    pub fn from_bytes_scope(
        bytes: &[u8],
        src: &str,
        scope: Scope,
    ) -> Result<Recording, RecordingError> {
        let bad = |message: String| RecordingError::Format {
            path: src.into(),
            message,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(bad("not an MCAP file (no MCAP magic at its start)".into()));
        }
        // Anything the indexes cannot answer is left to the linear scan,
        // whose errors say what is wrong.
        let parts = match super::indexed::read(bytes, scope.topics()) {
            Some(parts) => parts,
            None => linear(bytes, scope).map_err(bad)?,
        };
        super::assemble::assemble(parts, src)
    }
}

/// Every record in file order; a truncated file up to its cut.
fn linear(bytes: &[u8], scope: Scope) -> Result<Parts, String> {
    let mut parts = Parts::new();
    let mut saw_end = false;
    for rec in Records::new(bytes).keeping(scope.topics()) {
        let rec = match rec {
            Ok(r) => r,
            Err(e) if super::records::is_truncation(bytes) => {
                parts.truncated = Some(e.to_string());
                break;
            }
            Err(e) => {
                return Err(format!(
                    "corrupt ({e}): the file is damaged, not cut short; nothing of it is used"
                ));
            }
        };
        if matches!(rec, Record::DataEnd(_) | Record::Footer(_)) {
            saw_end = true;
        }
        parts.take(rec)?;
    }
    if !saw_end && parts.truncated.is_none() {
        parts.truncated = Some("the file ends before its data-end record".into());
    }
    Ok(parts)
}
