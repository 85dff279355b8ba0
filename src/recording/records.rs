//! MCAP records from a byte buffer, chunks flattened, with a bound on record
//! lengths. mcap's own `ChunkFlattener` sets no bound, so a corrupt length
//! inside a chunk made it reserve whatever the length said (found by the
//! `recording` fuzz target: an allocation of terabytes, an abort).

use std::collections::HashSet;

use mcap::McapResult;
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// No record of a valid file of `len` bytes is longer than this: the file
/// itself, or 64 times it for a record that compressed that well (at
/// least 16 MiB).
pub fn limit(len: usize) -> usize {
    len.saturating_mul(64).max(16 << 20)
}

/// Whether a read error means the file was cut short (a killed run, whose
/// complete chunks are usable) rather than damaged: a finished writer ends
/// the file with the MCAP magic, so a file without it was never finished
/// and its last chunk may be cut anywhere (an unexpected end of file, of a
/// chunk, or of a compressed stream); a finished file that fails to read is
/// corrupt.
pub fn is_truncation(bytes: &[u8]) -> bool {
    !bytes.ends_with(mcap::MAGIC)
}

/// Every record of `bytes` in file order, those inside chunks included.
/// The end magic is not required (a truncated file reads up to its cut).
pub struct Records<'a> {
    buf: &'a [u8],
    reader: LinearReader,
    /// Messages kept: None, all; else those on these topics' channels.
    keep: Option<Keep>,
}

/// The channels whose messages are decoded (the rest are skipped unread):
/// those on `topics`, learnt from the channel records as they pass (or known
/// beforehand, from a summary).
pub struct Keep {
    topics: &'static [&'static str],
    ids: HashSet<u16>,
}

impl Keep {
    pub fn new(topics: &'static [&'static str], ids: HashSet<u16>) -> Keep {
        Keep { topics, ids }
    }

    pub fn channel(&self, id: u16) -> bool {
        self.ids.contains(&id)
    }

    /// Whether a record is decoded: messages of unkept channels are not (a
    /// message record starts with its channel id, u16 little-endian).
    pub fn wants(&mut self, opcode: u8, data: &[u8]) -> bool {
        match opcode {
            MESSAGE => data.len() >= 2 && self.channel(u16::from_le_bytes([data[0], data[1]])),
            CHANNEL => {
                if let Ok(Record::Channel(c)) = mcap::parse_record(opcode, data)
                    && self.topics.iter().any(|t| within(t, &c.topic))
                {
                    self.ids.insert(c.id);
                }
                true
            }
            _ => true,
        }
    }
}

/// `topic` is `t` or one of its subtopics (`t/…`: the contact levels).
fn within(t: &str, topic: &str) -> bool {
    topic
        .strip_prefix(t)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('/'))
}

const MESSAGE: u8 = 0x05;
const CHANNEL: u8 = 0x04;

impl<'a> Records<'a> {
    pub fn new(bytes: &'a [u8]) -> Records<'a> {
        Records::with_options(bytes, bytes.len(), LinearReaderOptions::default())
    }

    /// The records of `part`, a run of whole records of a file of
    /// `file_len` bytes (no magic: a chunk, a metadata or attachment record).
    pub fn part(part: &'a [u8], file_len: usize) -> Records<'a> {
        let o = LinearReaderOptions::default().with_skip_start_magic(true);
        Records::with_options(part, file_len, o)
    }

    fn with_options(bytes: &'a [u8], file_len: usize, o: LinearReaderOptions) -> Records<'a> {
        Records {
            buf: bytes,
            // CRCs are checked: mcap checks none by default, and a digit
            // changed inside an uncompressed chunk was read as data. Chunks
            // are checked before any of their records is handed out.
            reader: LinearReader::new_with_options(
                o.with_skip_end_magic(true)
                    .with_record_length_limit(limit(file_len))
                    .with_prevalidate_chunk_crcs(true)
                    .with_validate_data_section_crc(true)
                    .with_validate_summary_section_crc(true),
            ),
            keep: None,
        }
    }

    /// Only messages on `topics` (and their subtopics, `topic/…`) are
    /// decoded (their channels are known from the channel records, which
    /// come before a channel's first message).
    pub fn keeping(mut self, topics: &'static [&'static str]) -> Self {
        self.keep = Some(Keep::new(topics, HashSet::new()));
        self
    }
}

impl Iterator for Records<'_> {
    type Item = McapResult<Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.buf.len());
                    self.reader.insert(len).copy_from_slice(&self.buf[..len]);
                    self.reader.notify_read(len);
                    self.buf = &self.buf[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    if !self.keep.as_mut().is_none_or(|k| k.wants(opcode, data)) {
                        continue;
                    }
                    return Some(mcap::parse_record(opcode, data).map(|r| r.into_owned()));
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_committed_recording_like_mcap_does() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        let bytes = std::fs::read(path).unwrap();
        let ours: Vec<_> = Records::new(&bytes).map(|r| r.unwrap()).collect();
        let theirs: Vec<_> = mcap::read::ChunkFlattener::new(&bytes)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(ours.len(), theirs.len());
        assert!(ours.len() > 1000);
    }

    #[test]
    fn the_fuzzers_oversized_record_is_an_error() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fuzz_regressions/recording/crash-oversized-record.mcap");
        let bytes = std::fs::read(path).unwrap();
        assert!(Records::new(&bytes).any(|r| r.is_err()));
    }
}
