//! The encoders of a trace's kept rows, one row at a time: the text of `trace.csv` and the bytes of
//! `trace.mcap` (see [`crate::output`] for what the files hold).
//!
//! They run in one of two places, with the same bytes as the result:
//! * after the run, over the kept columns ([`crate::output::write_run`] of a trace that did not
//!   stream), CSV and MCAP on two threads;
//! * **while the run goes on** ([`OutputEncoder`], started by
//!   [`crate::trace::Trace::stream_outputs`] for a CLI run): the kept rows go, in blocks, to the
//!   trace's worker thread (the one that hashes the digest), which encodes both files into
//!   memory; so the number formatting, the JSON messages and the LZ4 chunks take the second core
//!   during the simulation instead of the time after it, and the files are written from memory.
//!
//! The MCAP Metadata record (it holds the trace digest, known only at the end) is the last record
//! of the data section, after every message, in both places.

use crate::trace::Signal;
use std::collections::BTreeMap;
use std::io::{Cursor, Seek, Write};

/// Name of the MCAP Metadata record a run writes (see [`crate::scenario::RunOutput::metadata`]).
pub const MCAP_METADATA_NAME: &str = "evtraction";

/// Chunk size before compression [bytes]: a seek in Foxglove decompresses at most this much.
const MCAP_CHUNK_BYTES: u64 = 1 << 20;

/// The CSV header: the unique column names, comma-separated, and a newline.
pub(crate) fn csv_header(signals: &[Signal]) -> Vec<u8> {
    let names: Vec<&str> = signals.iter().map(|s| s.name).collect();
    let mut h = names.join(",").into_bytes();
    h.push(b'\n');
    h
}

/// Appends one CSV line of `row` to `out`: every value in the shortest round-trip form
/// ([`crate::floatfmt::push_lower_exp`]; `NaN`, `inf`, `-inf` for non-finite values).
pub(crate) fn csv_line(out: &mut Vec<u8>, row: &[f64]) {
    for (c, v) in row.iter().enumerate() {
        if c > 0 {
            out.push(b',');
        }
        crate::floatfmt::push_lower_exp(out, *v);
    }
    out.push(b'\n');
}

/// `trace.csv` as text: the header, then [`CsvText::row`] per kept row.
pub(crate) struct CsvText {
    bytes: Vec<u8>,
}

impl CsvText {
    /// The header of `signals`.
    pub fn new(signals: &[Signal]) -> Self {
        Self { bytes: csv_header(signals) }
    }
    /// Appends one kept row.
    pub fn row(&mut self, row: &[f64]) {
        csv_line(&mut self.bytes, row);
    }
    /// The text so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// JSON Schema of one channel: an object with one property per signal of the topic (named by
/// the signal's field, so every instance of a topic has the same schema) plus `t_s`, every
/// property `required`, a number or `null` (a non-finite value).
fn schema_for(signals: &[Signal], topic: &str, name: &str) -> String {
    let mut props = serde_json::Map::new();
    for s in signals.iter().filter(|s| s.topic == topic || s.name == "t_s") {
        props.insert(
            s.field.to_string(),
            serde_json::json!({
                "type": ["number", "null"],
                "description": format!("unit: {}; null where the value is not finite (NaN, ±inf)", s.unit)
            }),
        );
    }
    let required: Vec<&String> = props.keys().collect();
    serde_json::json!({ "title": name, "type": "object", "properties": props, "required": required })
        .to_string()
}

/// A channel of the MCAP: the topic and, for each of its signals and `t_s` in signal order, the
/// signal's index and the bytes before its value (`{"field":` for the first, `,"field":` for the
/// others).
type Channel = (&'static str, Vec<(usize, Vec<u8>)>);

/// The channels of a trace's MCAP, one per topic in order of first appearance.
fn channels(signals: &[Signal]) -> Vec<Channel> {
    let mut channels: Vec<Channel> = Vec::new();
    for s in signals {
        if !channels.iter().any(|(t, _)| *t == s.topic) {
            let keys = (signals.iter().enumerate())
                .filter(|(_, x)| x.topic == s.topic || x.name == "t_s")
                .enumerate()
                .map(|(n, (i, x))| (i, format!("{}\"{}\":", if n == 0 { '{' } else { ',' }, x.field).into()))
                .collect();
            channels.push((s.topic, keys));
        }
    }
    channels
}

/// `trace.mcap` written row by row into `W`: one channel per topic, each message's properties the
/// fields of the topic and `t_s`, a non-finite value as JSON `null` (never a number it is not),
/// schemas named by the schema prefix, LZ4-compressed chunks of 1 MiB with message and chunk
/// indexes and a summary; [`McapWriter::finish`] adds the Metadata record [`MCAP_METADATA_NAME`].
pub(crate) struct McapWriter<W: Write + Seek> {
    w: mcap::Writer<W>,
    channels: Vec<Channel>,
    ids: Vec<u16>,
    msg: Vec<u8>,
    num: zmij::Buffer,
    rows: u32,
}

impl<W: Write + Seek> McapWriter<W> {
    /// Starts the file in `w`: header, schemas and channels of `signals`.
    pub fn new(w: W, signals: &[Signal], schema_prefix: &str) -> mcap::McapResult<Self> {
        let mut w = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .chunk_size(Some(MCAP_CHUNK_BYTES))
            .profile("")
            .create(w)?;
        let channels = channels(signals);
        let mut ids = Vec::with_capacity(channels.len());
        for (topic, _) in &channels {
            let name = format!("{schema_prefix}{}", topic.trim_start_matches('/').replace('/', "."));
            let schema = schema_for(signals, topic, &name);
            let sid = w.add_schema(&name, "jsonschema", schema.as_bytes())?;
            ids.push(w.add_channel(sid, topic, "json", &BTreeMap::new())?);
        }
        Ok(Self { w, channels, ids, msg: Vec::with_capacity(4096), num: zmij::Buffer::new(), rows: 0 })
    }

    /// The messages of one kept row at `t_ns`, one per channel in channel order: the bytes of
    /// `{"field":<serde_json::Number>,…}` (whose Display is zmij's) without the formatting
    /// machinery; sequence = the row's index.
    pub fn row(&mut self, t_ns: u64, row: &[f64]) -> mcap::McapResult<()> {
        for ((_, keys), id) in self.channels.iter().zip(&self.ids) {
            self.msg.clear();
            for (i, key) in keys {
                self.msg.extend_from_slice(key);
                let v = row[*i];
                if v.is_finite() {
                    self.msg.extend_from_slice(self.num.format_finite(v).as_bytes());
                } else {
                    self.msg.extend_from_slice(b"null");
                }
            }
            self.msg.push(b'}');
            let header = mcap::records::MessageHeader {
                channel_id: *id,
                sequence: self.rows,
                log_time: t_ns,
                publish_time: t_ns,
            };
            self.w.write_to_known_channel(&header, &self.msg)?;
        }
        self.rows = self.rows.wrapping_add(1);
        Ok(())
    }

    /// Writes the Metadata record `metadata`, the summary and the footer; gives back `W`.
    pub fn finish(mut self, metadata: BTreeMap<String, String>) -> mcap::McapResult<W> {
        self.w.write_metadata(&mcap::records::Metadata { name: MCAP_METADATA_NAME.to_string(), metadata })?;
        self.w.finish()?;
        Ok(self.w.into_inner())
    }
}

/// Both trace files of a streamed run, in memory.
pub(crate) struct Encoded {
    /// `trace.csv`.
    pub csv: Vec<u8>,
    /// `trace.mcap`, or the MCAP writer's error message.
    pub mcap: Result<Vec<u8>, String>,
    /// Kept rows encoded.
    pub rows: usize,
}

/// The encoders of both trace files into memory, fed kept rows in blocks (on the trace's worker
/// thread, [`crate::trace::Trace::stream_outputs`]). An MCAP error is kept and reported by
/// [`OutputEncoder::finish`].
pub(crate) struct OutputEncoder {
    cols: usize,
    csv: CsvText,
    mcap: Result<McapWriter<Cursor<Vec<u8>>>, String>,
    rows: usize,
}

impl OutputEncoder {
    /// The encoders for rows of `signals`, MCAP schema names under `schema_prefix`, with memory
    /// reserved for about `rows_hint` kept rows (so that the buffers do not grow by copying).
    pub fn new(signals: &[Signal], schema_prefix: &str, rows_hint: usize) -> Self {
        let values = rows_hint.saturating_mul(signals.len());
        let mut csv = CsvText::new(signals);
        // About 20 bytes per value in either file (the shortest round-trip digits, a separator or
        // a JSON key; LZ4 takes the MCAP's keys back out); reserving is free where unused.
        csv.bytes.reserve(values.saturating_mul(24));
        let buf = Vec::with_capacity(values.saturating_mul(20));
        Self {
            cols: signals.len(),
            csv,
            mcap: McapWriter::new(Cursor::new(buf), signals, schema_prefix).map_err(|e| e.to_string()),
            rows: 0,
        }
    }

    /// Encodes kept rows: `values` row-major, one time [ns] per row in `times`.
    pub fn rows(&mut self, values: &[f64], times: &[u64]) {
        for (row, &t) in values.chunks_exact(self.cols.max(1)).zip(times) {
            self.csv.row(row);
            if let Ok(m) = &mut self.mcap
                && let Err(e) = m.row(t, row)
            {
                self.mcap = Err(e.to_string());
            }
            self.rows += 1;
        }
    }

    /// Both files, the MCAP finished with the Metadata `metadata` (an MCAP error as its message).
    pub fn finish(self, metadata: BTreeMap<String, String>) -> Encoded {
        let mcap =
            self.mcap.and_then(|m| m.finish(metadata).map_err(|e| e.to_string())).map(Cursor::into_inner);
        Encoded { csv: self.csv.into_bytes(), mcap, rows: self.rows }
    }
}
