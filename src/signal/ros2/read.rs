//! The MCAP container (<https://mcap.dev/spec>): records framed as an opcode, a
//! `u64` length and a body, parsed with the `mcap` crate; chunks decompressed
//! (zstd, lz4 with the `compression` feature) and their CRCs checked.
//!
//! The data section is read linearly, so a file without a summary (a recorder
//! that was killed) reads up to its first broken record. A record that parses
//! badly but whose length is sound (a chunk with a wrong CRC or a bad
//! compressed stream, a malformed message record) is skipped whole and reading
//! goes on; where the framing itself breaks, reading resumes at the next chunk
//! the summary's chunk indexes list, if the file has a readable summary, and
//! stops otherwise. Each such problem is recorded with its byte offset.

use super::{Channel, McapRecording, Message, Ros2Error};
use mcap::records::{op, Record};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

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
    // Without the end magic there is no footer to find the summary by; the
    // linear read reports where the file ends.
    let summary = match mcap::Summary::read(bytes) {
        _ if !bytes.ends_with(mcap::MAGIC) => None,
        Ok(s) => s,
        Err(e) => {
            r.problems.push(format!(
                "summary section: {e}; reading the data section without it"
            ));
            None
        }
    };
    let resume: Vec<u64> = summary
        .iter()
        .flat_map(|s| s.chunk_indexes.iter().map(|c| c.chunk_start_offset))
        .collect();
    r.read_data(bytes, &resume);
    if let Some(s) = &summary {
        r.add_summary(s);
    }
    Ok(r.finish(path))
}

impl Reading {
    /// The top-level records, from after the magic to the data end record.
    fn read_data(&mut self, bytes: &[u8], resume: &[u64]) {
        let mut pos = mcap::MAGIC.len();
        loop {
            let Some(head) = bytes.get(pos..pos + 9) else {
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
                let next = resume.iter().copied().filter(|&o| o > pos as u64).min();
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
    fn add_summary(&mut self, s: &mcap::Summary) {
        for (id, sc) in &s.schemas {
            let v = (sc.name.clone(), sc.encoding.clone(), sc.data.to_vec());
            self.schemas.entry(*id).or_insert(v);
        }
        for (id, c) in &s.channels {
            let rec = mcap::records::Channel {
                id: *id,
                schema_id: c.schema.as_ref().map(|s| s.id).unwrap_or(0),
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
            };
            self.channels.entry(*id).or_insert((rec, 0));
        }
        if let Some(st) = &s.stats {
            let read = self.messages.len() as u64;
            if read < st.message_count {
                self.problems.push(format!(
                    "the summary counts {} messages, {read} were readable",
                    st.message_count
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
