//! Reading a finished recording through its summary section: metadata and
//! attachments by their indexes, and only the chunks that hold messages of
//! the topics asked for, their other messages skipped undecoded. Used only
//! when the data-section and summary CRCs are present and match, so what it
//! reads is what a writer wrote; anything else (no summary, a CRC of 0, a
//! mismatch, a bad index) returns None and the caller scans linearly.

use std::collections::HashSet;

use mcap::read::{Summary, footer};
use mcap::records::Record;

use super::parts::Parts;
use super::records::{Keep, Records, limit};

const CHUNK: u8 = 0x06;

/// Data-end record: opcode, record length 4 (u64), data-section CRC (u32).
const DATA_END_LEN: usize = 1 + 8 + 4;
const DATA_END: u8 = 0x0F;
/// Footer: opcode, length, summary start, summary offset start, CRC; then the magic.
const FOOTER_CRC_AT_END: usize = 4 + 8;

/// The parts of `bytes` holding `topics`' messages, or None (scan linearly).
pub fn read(bytes: &[u8], topics: &'static [&'static str]) -> Option<Parts> {
    let summary = checked_summary(bytes)?;
    let mut parts = Parts::new();
    let len = bytes.len();
    let slice = |offset: u64, length: u64| {
        let start = usize::try_from(offset).ok()?;
        let end = start.checked_add(usize::try_from(length).ok()?)?;
        bytes.get(start..end)
    };
    let mut indexes: Vec<(u64, u64)> = summary
        .metadata_indexes
        .iter()
        .map(|m| (m.offset, m.length))
        .chain(
            summary
                .attachment_indexes
                .iter()
                .map(|a| (a.offset, a.length)),
        )
        .collect();
    // File order, so a name written twice keeps its last value as a scan would.
    indexes.sort_unstable();
    for (offset, length) in indexes {
        for rec in Records::part(slice(offset, length)?, len) {
            parts.take(rec.ok()?).ok()?;
        }
    }
    let mut ids = HashSet::new();
    for (id, c) in &summary.channels {
        parts.topics.insert(*id, c.topic.clone());
        if topics.contains(&c.topic.as_str()) {
            ids.insert(*id);
        }
    }
    let mut keep = Keep::new(topics, ids);
    let mut chunks: Vec<_> = summary.chunk_indexes.iter().collect();
    chunks.sort_unstable_by_key(|c| c.chunk_start_offset);
    // One decompression context for every chunk (mcap makes one a chunk,
    // which cost more than the decompression itself).
    let mut zstd = zstd::bulk::Decompressor::new().ok()?;
    let mut buf = Vec::new();
    for c in chunks {
        // A chunk without a message index may hold anything: read it.
        let indexed = !c.message_index_offsets.is_empty();
        if indexed && !c.message_index_offsets.keys().any(|&k| keep.channel(k)) {
            continue;
        }
        let record = slice(c.chunk_start_offset, c.chunk_length)?;
        if record.first() != Some(&CHUNK) || record.len() < 9 {
            return None;
        }
        let Record::Chunk { header, data } = mcap::parse_record(CHUNK, &record[9..]).ok()? else {
            return None;
        };
        let size = usize::try_from(header.uncompressed_size).ok()?;
        if size > limit(len) {
            return None;
        }
        let body: &[u8] = match header.compression.as_str() {
            "" => &data,
            "zstd" => {
                buf.clear();
                buf.reserve(size);
                zstd.decompress_to_buffer(&data, &mut buf).ok()?;
                &buf
            }
            _ => return None,
        };
        if body.len() != size
            || (header.uncompressed_crc != 0 && crc32fast::hash(body) != header.uncompressed_crc)
        {
            return None;
        }
        take_chunk(body, &mut keep, &mut parts)?;
    }
    Some(parts)
}

/// The records of a decompressed chunk: those `keep` wants decoded, the
/// rest skipped unread.
fn take_chunk(mut body: &[u8], keep: &mut Keep, parts: &mut Parts) -> Option<()> {
    while !body.is_empty() {
        let opcode = *body.first()?;
        let n = usize::try_from(u64::from_le_bytes(body.get(1..9)?.try_into().ok()?)).ok()?;
        let data = body.get(9..9usize.checked_add(n)?)?;
        body = &body[9 + n..];
        if keep.wants(opcode, data) {
            parts.take(mcap::parse_record(opcode, data).ok()?).ok()?;
        }
    }
    Some(())
}

/// The summary of a finished file whose data section and summary both
/// carry a CRC that matches.
fn checked_summary(bytes: &[u8]) -> Option<Summary> {
    let f = footer(bytes).ok()?;
    let start = usize::try_from(f.summary_start).ok()?;
    let data_end = start.checked_sub(DATA_END_LEN)?;
    let record = bytes.get(data_end..start)?;
    if record[0] != DATA_END || record[1..9] != 4u64.to_le_bytes() {
        return None;
    }
    let data_crc = u32::from_le_bytes(record[9..13].try_into().ok()?);
    let crc_at = bytes.len().checked_sub(FOOTER_CRC_AT_END)?;
    let summary_crc = u32::from_le_bytes(bytes.get(crc_at..crc_at + 4)?.try_into().ok()?);
    if start == 0 || data_crc == 0 || summary_crc == 0 || f.summary_crc != summary_crc {
        return None;
    }
    if crc32fast::hash(&bytes[..data_end]) != data_crc
        || crc32fast::hash(bytes.get(start..crc_at)?) != summary_crc
    {
        return None;
    }
    let summary = Summary::read(bytes).ok()??;
    (!summary.chunk_indexes.is_empty()).then_some(summary)
}

#[cfg(test)]
mod tests {
    use super::super::schema::{GROUND_TRUTH_CONTACT, JOINT_STATES, PROBE_CONTACT};
    use super::*;

    fn committed() -> Vec<u8> {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/three_plates.mcap");
        std::fs::read(path).unwrap()
    }

    #[test]
    fn the_indexes_give_what_a_scan_gives() {
        let bytes = committed();
        let all = &[JOINT_STATES, PROBE_CONTACT, GROUND_TRUTH_CONTACT];
        let fast = read(&bytes, all).expect("the committed recording has a checked summary");
        let mut slow = Parts::new();
        for rec in Records::new(&bytes) {
            slow.take(rec.unwrap()).unwrap();
        }
        assert_eq!(fast.meta, slow.meta);
        assert_eq!(fast.attachments, slow.attachments);
        assert_eq!(fast.topics, slow.topics);
        assert_eq!(fast.contacts, slow.contacts);
        assert_eq!(fast.truth, slow.truth);
        assert_eq!(fast.joint_states, slow.joint_states);
        assert!(!fast.contacts.is_empty() && !fast.joint_states.is_empty());
        let contacts = read(&bytes, &[PROBE_CONTACT]).unwrap();
        assert!(contacts.joint_states.is_empty() && contacts.truth.is_empty());
        assert_eq!(contacts.contacts, slow.contacts);
    }

    #[test]
    fn a_changed_byte_or_a_cut_is_left_to_the_scan() {
        let bytes = committed();
        let topics = &[PROBE_CONTACT];
        for at in [20, bytes.len() / 2, bytes.len() - 40] {
            let mut b = bytes.clone();
            b[at] ^= 0x10;
            assert!(read(&b, topics).is_none(), "byte {at} changed");
        }
        assert!(read(&bytes[..bytes.len() - 1], topics).is_none());
    }
}
