//! Writers: `config.toml` (the effective config), `metrics.json`, `trace.csv` (units in the
//! column names) and `trace.mcap` (JSON messages with a JSON Schema per channel, `log_time` in ns —
//! what Foxglove reads — in LZ4-compressed chunks with a chunk index and summary, plus one
//! `evtraction` Metadata record: config, engine version, git commit, digest).
//!
//! Every file is written through [`atomic`]: under a temporary name, renamed when complete, with
//! `metrics.json` last and a `run.json` marker; an error names the file and what was being done.

use crate::atomic::{self, RunMarker, Transaction};
use crate::error::{EngineError, Result};
use crate::scenario::RunOutput;
use crate::trace::Trace;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;

/// The directory and the plain file name of `path`.
fn split_path(path: &Path) -> Result<(&Path, &str)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name =
        path.file_name().and_then(|n| n.to_str()).filter(|n| !n.starts_with('.')).ok_or_else(|| {
            crate::error::config_err("out", format!("`{}` is not a file name", path.display()))
        })?;
    Ok((dir, name))
}

/// Writes one file atomically: under a temporary name in its directory, flushed and synced,
/// then renamed over `path`; on an error (or a signal, see [`atomic::signals`]) nothing is left
/// under either name. Errors name `path`.
pub fn write_file(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<()> {
    let (dir, name) = split_path(path)?;
    let mut t = Transaction::begin_existing(dir);
    t.file(name, |w| write(w))?;
    t.commit_single()
}

/// Writes any serialisable value as pretty JSON (atomically, see [`write_file`]).
pub fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    write_file(path, |f| f.write_all(json_text(v).as_bytes()))
}

/// Pretty JSON of a value with a final newline (what [`write_json`] writes).
pub fn json_text<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).expect("serialisable") + "\n"
}

/// Writes the kept rows as CSV; the header has the unique column names, with the units
/// (`speed_mech_rad_s`, `motor/1.fz_n`); a non-finite value is written as `NaN`, `inf`, `-inf`.
pub fn write_csv(path: &Path, trace: &Trace) -> Result<()> {
    write_file(path, |f| csv_rows(f, trace))
}

fn csv_rows(f: &mut dyn Write, trace: &Trace) -> std::io::Result<()> {
    let names: Vec<&str> = trace.signals().iter().map(|s| s.name).collect();
    writeln!(f, "{}", names.join(","))?;
    let cols = trace.columns();
    let mut line = String::new();
    for r in 0..trace.len() {
        line.clear();
        for (c, col) in cols.iter().enumerate() {
            if c > 0 {
                line.push(',');
            }
            crate::floatfmt::push_lower_exp(&mut line, col[r]);
        }
        writeln!(f, "{line}")?;
    }
    Ok(())
}

/// Writes rows of plain numbers under a header (atomically, see [`write_file`]).
pub fn write_rows_csv<const N: usize>(path: &Path, header: &str, rows: &[[f64; N]]) -> Result<()> {
    write_file(path, |f| f.write_all(rows_csv_text(header, rows).as_bytes()))
}

/// CSV of plain rows under a header (what [`write_rows_csv`] writes).
pub fn rows_csv_text<const N: usize>(header: &str, rows: &[[f64; N]]) -> String {
    let mut s = String::with_capacity(rows.len() * N * 12 + header.len() + 1);
    s.push_str(header);
    s.push('\n');
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// JSON Schema of one channel: an object with one property per signal of the topic (named by
/// the signal's field, so every instance of a topic has the same schema) plus `t_s`, every
/// property `required`, a number or `null` (a non-finite value).
fn schema_for(trace: &Trace, topic: &str, name: &str) -> String {
    let mut props = serde_json::Map::new();
    for s in trace.signals().iter().filter(|s| s.topic == topic || s.name == "t_s") {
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

/// Name of the MCAP Metadata record a run writes (see [`RunOutput::metadata`]).
pub const MCAP_METADATA_NAME: &str = "evtraction";

/// Chunk size before compression [bytes]: a seek in Foxglove decompresses at most this much.
const MCAP_CHUNK_BYTES: u64 = 1 << 20;

/// Writes a run's trace as MCAP (atomically, see [`write_file`]): one channel per topic of the
/// trace's signals, each message's properties the fields of the topic (`speed_mech_rad_s` on
/// `/motor/1`, …) and `t_s`, a non-finite value as JSON `null` (never a number it is not);
/// schemas named by `schema_prefix`; LZ4-compressed chunks of [`MCAP_CHUNK_BYTES`] with message
/// and chunk indexes and a summary; and the Metadata record [`MCAP_METADATA_NAME`] with
/// [`RunOutput::metadata`].
pub fn write_mcap(path: &Path, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    let (dir, name) = split_path(path)?;
    let mut t = Transaction::begin_existing(dir);
    mcap_file(&mut t, name, run, schema_prefix)?;
    t.commit_single()
}

fn mcap_file(t: &mut Transaction, name: &str, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    let path = t.dir().join(name);
    let mut err = None;
    let r = t.file(name, |w| {
        mcap_messages(w, run, schema_prefix).map_err(|e| match e {
            mcap::McapError::Io(source) => source,
            other => {
                let m = other.to_string();
                err = Some(m.clone());
                std::io::Error::other(m)
            }
        })
    });
    match (r, err) {
        (Err(_), Some(message)) => Err(EngineError::Mcap { path, message }),
        (r, _) => r,
    }
}

fn mcap_messages<W: Write + Seek>(w: W, run: &RunOutput, schema_prefix: &str) -> mcap::McapResult<()> {
    let trace = &run.trace;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(MCAP_CHUNK_BYTES))
        .profile("")
        .create(w)?;
    w.write_metadata(&mcap::records::Metadata {
        name: MCAP_METADATA_NAME.to_string(),
        metadata: run.metadata(),
    })?;
    let mut topics: Vec<&'static str> = Vec::new();
    for s in trace.signals() {
        if !topics.contains(&s.topic) {
            topics.push(s.topic);
        }
    }
    let mut channels = Vec::new();
    for topic in &topics {
        let name = format!("{schema_prefix}{}", topic.trim_start_matches('/').replace('/', "."));
        let schema = schema_for(trace, topic, &name);
        let sid = w.add_schema(&name, "jsonschema", schema.as_bytes())?;
        let cid = w.add_channel(sid, topic, "json", &BTreeMap::new())?;
        let idx: Vec<usize> = trace
            .signals()
            .iter()
            .enumerate()
            .filter(|(_, s)| s.topic == *topic || s.name == "t_s")
            .map(|(i, _)| i)
            .collect();
        channels.push((cid, idx));
    }
    let cols = trace.columns();
    let fields: Vec<&str> = trace.signals().iter().map(|s| s.field).collect();
    let mut buf = Vec::with_capacity(1024);
    let mut num = zmij::Buffer::new();
    for (r, &t_ns) in trace.log_time_ns().iter().enumerate() {
        for (cid, idx) in &channels {
            buf.clear();
            buf.push(b'{');
            for (n, &i) in idx.iter().enumerate() {
                if n > 0 {
                    buf.push(b',');
                }
                let v = cols[i][r];
                // The bytes of `"field":<serde_json::Number>` (whose Display is zmij's), without
                // the formatting machinery; a non-finite value is `null`, never a number.
                buf.push(b'"');
                buf.extend_from_slice(fields[i].as_bytes());
                buf.extend_from_slice(b"\":");
                if v.is_finite() {
                    buf.extend_from_slice(num.format_finite(v).as_bytes());
                } else {
                    buf.extend_from_slice(b"null");
                }
            }
            buf.push(b'}');
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: *cid,
                    sequence: r as u32,
                    log_time: t_ns,
                    publish_time: t_ns,
                },
                &buf,
            )?;
        }
    }
    w.finish()?;
    Ok(())
}

/// Writes a registry run's outputs into `dir` (created if needed) as one [`Transaction`]:
/// `config.toml` (the effective config: `--config DIR/config.toml` reproduces the run),
/// `trace.csv`, `trace.mcap`, the `run.json` marker and, last, `metrics.json` (the run's own
/// text, in the metric types' field order).
pub fn write_run(dir: &Path, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    write_run_in(Transaction::begin(dir)?, run, schema_prefix)
}

/// As [`write_run`], into an open transaction (a test can inject a write fault into it first).
pub fn write_run_in(mut t: Transaction, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    t.text("config.toml", &run.config)?;
    t.file("trace.csv", |w| csv_rows(w, &run.trace))?;
    mcap_file(&mut t, "trace.mcap", run, schema_prefix)?;
    t.text(atomic::METRICS, &run.metrics_json)?;
    t.commit(RunMarker::new(&run.scenario, Some(&run.digest)))
}

/// Writes the files of a command that is not a registry run (`robustness`, `compare-dtc`,
/// `sweep`, `open-loop`) into `dir` as one [`Transaction`] with a `run.json` marker: each
/// `(name, text)` in order (a `metrics.json` among them last).
pub fn write_files(dir: &Path, command: &str, digest: Option<&str>, files: &[(&str, &str)]) -> Result<()> {
    let mut t = Transaction::begin(dir)?;
    for (name, text) in files {
        t.text(name, text)?;
    }
    t.commit(RunMarker::new(command, digest))
}
