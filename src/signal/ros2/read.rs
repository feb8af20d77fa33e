//! The MCAP container (<https://mcap.dev/spec>): records framed as an opcode, a
//! `u64` length and a body, parsed with the `mcap` crate; chunks decompressed
//! (zstd, lz4 with the `compression` feature, [`super::decompress`]), their
//! records framed here and their CRCs checked.
//!
//! The data section is read linearly, so a file without a summary (a recorder
//! that was killed) reads up to its first broken record. A record that parses
//! badly but whose length is sound (a chunk with a wrong CRC or a bad
//! compressed stream, a malformed message record) is skipped whole and reading
//! goes on; where the framing itself breaks, reading resumes at the next chunk
//! the summary's chunk indexes list, if the file has a readable summary, and
//! stops otherwise. Each such problem is recorded with its byte offset.

use super::decompress::decompress;
use super::{Channel, McapRecording, Message, Ros2Error};
use mcap::records::{op, Record};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The data-section records the reader uses; the others (attachments,
/// metadata, indexes) are skipped by their length without being parsed, so a
/// malformed one cannot reach the `mcap` crate's parsers (some of which index
/// past short bodies).
const DATA_OPS: [u8; 4] = [op::SCHEMA, op::CHANNEL, op::MESSAGE, op::CHUNK];

/// The summary-section records the reader uses.
const SUMMARY_OPS: [u8; 4] = [op::SCHEMA, op::CHANNEL, op::CHUNK_INDEX, op::STATISTICS];

/// The records a chunk may hold (MCAP spec: schema, channel, message).
const CHUNK_OPS: [u8; 3] = [op::SCHEMA, op::CHANNEL, op::MESSAGE];

/// Refuse chunks that claim to expand to more than this.
const MAX_CHUNK: u64 = 1 << 30;

/// A schema record: `(name, encoding, data)`.
type Schema = (String, String, Vec<u8>);

#[derive(Default)]
struct Reading {
    schemas: HashMap<u16, Schema>,
    /// Channel records: `(record, schema id, file offset)`.
    channels: BTreeMap<u16, (mcap::records::Channel, u64)>,
    messages: Vec<Message>,
    problems: Vec<String>,
}

/// Read an MCAP file from its bytes (`path` names it in messages).
pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<McapRecording, Ros2Error> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(Ros2Error::Format {
            path: path.to_path_buf(),
            offset: 0,
            problem: "not an MCAP file: it does not start with the MCAP magic bytes".into(),
        });
    }
    let mut r = Reading::default();
    let summary = match read_summary(bytes) {
        Ok(s) => s,
        Err(problem) => {
            r.problems.push(format!(
                "summary section: {problem}; reading the data section without it"
            ));
            None
        }
    };
    let resume: Vec<u64> = summary
        .iter()
        .flat_map(|s| s.chunk_starts.clone())
        .collect();
    r.read_data(bytes, &resume);
    if let Some(s) = summary {
        r.add_summary(s);
    }
    Ok(r.finish(path))
}

impl Reading {
    /// The top-level records, from after the magic to the data end record.
    fn read_data(&mut self, bytes: &[u8], resume: &[u64]) {
        let mut pos = mcap::MAGIC.len();
        loop {
            let Some(head) = pos.checked_add(9).and_then(|e| bytes.get(pos..e)) else {
                self.problems.push(format!(
                    "offset {pos}: the file ends before its data end record (truncated, or the recorder did not close it)"
                ));
                return;
            };
            let op = head[0];
            let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0; 8]));
            let end = (pos as u64 + 9)
                .checked_add(len)
                .filter(|&e| e <= bytes.len() as u64);
            let Some(end) = end else {
                let next = resume
                    .iter()
                    .copied()
                    .filter(|&o| o > pos as u64 && o < bytes.len() as u64)
                    .min();
                self.problems.push(format!(
                    "offset {pos}: record (opcode {op:#04x}) of {len} bytes runs past the end of the file ({} bytes): truncated file; {}",
                    bytes.len(),
                    match next {
                        Some(n) => format!("resuming at the next indexed chunk, offset {n}"),
                        None => "the records from here on are skipped".into(),
                    }
                ));
                match next {
                    Some(n) => {
                        pos = n as usize;
                        continue;
                    }
                    None => return,
                }
            };
            if op == op::DATA_END || op == op::FOOTER {
                return;
            }
            if !DATA_OPS.contains(&op) {
                pos = end as usize;
                continue;
            }
            let body = &bytes[pos + 9..end as usize];
            match mcap::read::parse_record(op, body) {
                Ok(Record::Chunk { header, data }) => self.read_chunk(pos as u64, header, &data),
                Ok(rec) => self.add(rec, pos as u64, None),
                Err(e) => self.problems.push(format!(
                    "offset {pos}: record (opcode {op:#04x}): {e}; the record is skipped"
                )),
            }
            pos = end as usize;
        }
    }

    /// A chunk's records, kept only if the whole chunk reads (CRC included).
    fn read_chunk(&mut self, at: u64, header: mcap::records::ChunkHeader, data: &[u8]) {
        if header.uncompressed_size > MAX_CHUNK {
            self.problems.push(format!(
                "offset {at}: chunk claims {} uncompressed bytes (limit {MAX_CHUNK}); the chunk is skipped",
                header.uncompressed_size
            ));
            return;
        }
        let compression = header.compression.clone();
        let decompressed;
        let (header, data) = if compression.is_empty() {
            (header, data)
        } else {
            match decompress(&compression, data, header.uncompressed_size) {
                Ok(d) => decompressed = d,
                Err(e) => {
                    self.problems.push(format!(
                        "offset {at}: chunk (compression `{compression}`): {e}; the chunk is skipped"
                    ));
                    return;
                }
            }
            let plain = mcap::records::ChunkHeader {
                compression: String::new(),
                compressed_size: decompressed.len() as u64,
                ..header
            };
            (plain, &decompressed[..])
        };
        if let Some(problem) = framing_problem(&header, data) {
            self.problems
                .push(format!("offset {at}: {problem}; the chunk is skipped"));
            return;
        }
        self.read_records(at, &compression, header, data);
    }

    /// The records of a chunk whose framing is checked, all or none of them.
    fn read_records(
        &mut self,
        at: u64,
        compression: &str,
        header: mcap::records::ChunkHeader,
        data: &[u8],
    ) {
        let reader = match mcap::read::ChunkReader::new(header, data) {
            Ok(r) => r,
            Err(e) => {
                self.problems.push(format!(
                    "offset {at}: chunk (compression `{compression}`): {e}; the chunk is skipped"
                ));
                return;
            }
        };
        let mut records = Vec::new();
        for (k, rec) in reader.enumerate() {
            match rec {
                Ok(rec) => records.push((k, rec)),
                Err(e @ mcap::McapError::BadChunkCrc { .. }) => {
                    self.problems.push(format!(
                        "offset {at}: chunk: {e}; its {k} record(s) are skipped"
                    ));
                    return;
                }
                Err(e) => {
                    self.problems.push(format!(
                        "offset {at}: chunk record {k}: {e}; the chunk's {k} record(s) read are skipped with it"
                    ));
                    return;
                }
            }
        }
        for (k, rec) in records {
            self.add(rec, at, Some(k));
        }
    }

    /// One schema, channel or message record, at file offset `at` (of the chunk
    /// holding it, as record `k`).
    fn add(&mut self, rec: Record<'_>, at: u64, k: Option<usize>) {
        match rec {
            Record::Schema { header, data } => {
                let s = (header.name, header.encoding, data.into_owned());
                self.schemas.entry(header.id).or_insert(s);
            }
            Record::Channel(c) => {
                self.channels.entry(c.id).or_insert((c, at));
            }
            Record::Message { header, data } => self.messages.push(Message {
                channel: header.channel_id,
                time: header.log_time as f64 * 1e-9,
                offset: at,
                index: k,
                data: data.into_owned(),
            }),
            _ => {}
        }
    }

    /// Schemas and channels the data section lacks, and a check of the count.
    fn add_summary(&mut self, s: SummaryRecords) {
        for (rec, at) in s.records {
            match rec {
                Record::Schema { .. } | Record::Channel(_) => self.add(rec, at, None),
                _ => {}
            }
        }
        if let Some(count) = s.message_count {
            let read = self.messages.len() as u64;
            if read < count {
                self.problems.push(format!(
                    "the summary counts {count} messages, {read} were readable"
                ));
            }
        }
    }

    fn finish(self, path: &Path) -> McapRecording {
        let channels = self
            .channels
            .into_iter()
            .map(|(id, (c, offset))| {
                let schema = self.schemas.get(&c.schema_id);
                let ch = Channel {
                    id,
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    msg_type: schema.map(|s| s.0.clone()).unwrap_or_default(),
                    schema_encoding: schema.map(|s| s.1.clone()).unwrap_or_default(),
                    schema: schema.map(|s| s.2.clone()),
                    offset,
                };
                (id, ch)
            })
            .collect();
        McapRecording {
            path: path.to_path_buf(),
            channels,
            messages: self.messages,
            problems: self.problems,
        }
    }
}

/// Why a chunk's (decompressed) records cannot be framed safely, if they cannot:
/// a size other than declared, a record running past the end, or a record a chunk
/// cannot hold.
fn framing_problem(header: &mcap::records::ChunkHeader, data: &[u8]) -> Option<String> {
    if header.compressed_size != data.len() as u64 {
        return Some(format!(
            "chunk declares {} record bytes but holds {}",
            header.compressed_size,
            data.len()
        ));
    }
    if let Some((k, p, len)) = broken_framing(data) {
        return Some(format!(
            "chunk record {k} (byte {p} of the chunk) claims {len} bytes, past the chunk's end"
        ));
    }
    foreign_record(data).map(|(k, p, op)| format!(
        "chunk record {k} (byte {p} of the chunk) has opcode {op:#04x}, which a chunk cannot hold (only schema, channel and message records)"
    ))
}

/// The first record of an uncompressed chunk's records `data` whose length
/// runs past the chunk: its index, its byte in the chunk and its length. The
/// `mcap` crate adds the 9-byte record header to a record's length and
/// subtracts it from the chunk's declared size unchecked (overflow panics in
/// debug builds), so the framing and the declared size are checked here first.
fn broken_framing(data: &[u8]) -> Option<(usize, usize, u64)> {
    let (mut pos, mut k) = (0usize, 0usize);
    while data.len() - pos >= 9 {
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&data[pos + 1..pos + 9]);
        let len = u64::from_le_bytes(len_bytes);
        let room = (data.len() - pos - 9) as u64;
        if len > room {
            return Some((k, pos, len));
        }
        pos += 9 + len as usize;
        k += 1;
    }
    None
}

/// The first record of a soundly framed chunk's records `data` whose opcode a
/// chunk may not hold: its index, its byte in the chunk and its opcode.
fn foreign_record(data: &[u8]) -> Option<(usize, usize, u8)> {
    let (mut pos, mut k) = (0usize, 0usize);
    while data.len() - pos >= 9 {
        if !CHUNK_OPS.contains(&data[pos]) {
            return Some((k, pos, data[pos]));
        }
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&data[pos + 1..pos + 9]);
        pos += 9 + u64::from_le_bytes(len_bytes) as usize;
        k += 1;
    }
    None
}

/// What the summary section holds that the reader uses: its schema and channel
/// records (with their offsets), the chunk indexes' chunk starts and the
/// statistics' message count.
struct SummaryRecords {
    records: Vec<(Record<'static>, u64)>,
    chunk_starts: Vec<u64>,
    message_count: Option<u64>,
}

/// The summary section found through the footer (`None`: the file has none,
/// or no end magic to find the footer by). Read with the same record framing
/// as the data section, each record parsed on its own (the `mcap` crate's
/// summary reader overflows on some malformed lengths).
fn read_summary(bytes: &[u8]) -> Result<Option<SummaryRecords>, String> {
    const FOOTER: usize = 1 + 8 + 20;
    let tail = mcap::MAGIC.len() + FOOTER;
    if !bytes.ends_with(mcap::MAGIC) || bytes.len() < mcap::MAGIC.len() + tail {
        return Ok(None);
    }
    let at = bytes.len() - tail;
    let footer = match mcap::read::parse_record(bytes[at], &bytes[at + 9..at + FOOTER]) {
        Ok(Record::Footer(f)) => f,
        Ok(_) => {
            return Err(format!(
                "offset {at}: no footer record before the end magic"
            ))
        }
        Err(e) => return Err(format!("offset {at}: footer: {e}")),
    };
    if footer.summary_start == 0 {
        return Ok(None);
    }
    let start = usize::try_from(footer.summary_start)
        .ok()
        .filter(|&s| s >= mcap::MAGIC.len() && s <= at)
        .ok_or_else(|| {
            format!(
                "offset {at}: footer: summary start {} is outside the file",
                footer.summary_start
            )
        })?;
    let mut s = SummaryRecords {
        records: Vec::new(),
        chunk_starts: Vec::new(),
        message_count: None,
    };
    let mut pos = start;
    while pos < at {
        let head = bytes
            .get(pos..pos + 9)
            .ok_or(format!("offset {pos}: record header runs past the footer"))?;
        let mut len = [0u8; 8];
        len.copy_from_slice(&head[1..]);
        let len = u64::from_le_bytes(len);
        let end = (pos as u64 + 9)
            .checked_add(len)
            .filter(|&e| e <= at as u64)
            .ok_or(format!(
                "offset {pos}: record of {len} bytes runs past the footer"
            ))? as usize;
        if !SUMMARY_OPS.contains(&head[0]) {
            pos = end;
            continue;
        }
        match mcap::read::parse_record(head[0], &bytes[pos + 9..end]) {
            Ok(Record::ChunkIndex(c)) => s.chunk_starts.push(c.chunk_start_offset),
            Ok(Record::Statistics(st)) => s.message_count = Some(st.message_count),
            Ok(rec @ (Record::Schema { .. } | Record::Channel(_))) => {
                s.records.push((rec.into_owned(), pos as u64));
            }
            Ok(_) => {}
            Err(e) => {
                return Err(format!(
                    "offset {pos}: record (opcode {:#04x}): {e}",
                    head[0]
                ))
            }
        }
        pos = end;
    }
    Ok(Some(s))
}
