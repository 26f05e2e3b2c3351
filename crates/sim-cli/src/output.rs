//! Writers: `config.toml` (the effective config), `metrics.json`, `trace.csv` (units in the
//! column names) and `trace.mcap` (JSON messages with a JSON Schema per channel, `log_time` in ns —
//! what Foxglove reads — in LZ4-compressed chunks with a chunk index and summary, plus one
//! `evtraction` Metadata record: config, engine version, git commit, digest).

use crate::error::{EngineError, IoContext, Result};
use crate::scenario::RunOutput;
use crate::trace::Trace;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes any serialisable value as pretty JSON.
pub fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let write = || -> std::io::Result<()> {
        let mut f = BufWriter::new(File::create(path)?);
        serde_json::to_writer_pretty(&mut f, v).map_err(std::io::Error::other)?;
        f.write_all(b"\n")?;
        f.flush()
    };
    write().at(path, "write")
}

/// Writes the kept rows as CSV; the header has the unique column names, with the units
/// (`speed_mech_rad_s`, `motor/1.fz_n`).
pub fn write_csv(path: &Path, trace: &Trace) -> Result<()> {
    csv_rows(path, trace).at(path, "write")
}

fn csv_rows(path: &Path, trace: &Trace) -> std::io::Result<()> {
    let mut f = BufWriter::new(File::create(path)?);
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
    f.flush()?;
    Ok(())
}

/// Writes rows of plain numbers under a header.
pub fn write_rows_csv<const N: usize>(path: &Path, header: &str, rows: &[[f64; N]]) -> Result<()> {
    let write = || -> std::io::Result<()> {
        let mut f = BufWriter::new(File::create(path)?);
        writeln!(f, "{header}")?;
        for r in rows {
            let s: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            writeln!(f, "{}", s.join(","))?;
        }
        f.flush()
    };
    write().at(path, "write")
}

/// JSON Schema of one channel: an object with one number property per signal of the topic (named
/// by the signal's field, so every instance of a topic has the same schema) plus `t_s`, every
/// property `required`.
fn schema_for(trace: &Trace, topic: &str, name: &str) -> String {
    let mut props = serde_json::Map::new();
    for s in trace.signals().iter().filter(|s| s.topic == topic || s.name == "t_s") {
        props.insert(
            s.field.to_string(),
            serde_json::json!({ "type": "number", "description": format!("unit: {}", s.unit) }),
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

/// Writes a run's trace as MCAP: one channel per topic of the trace's signals, each message's
/// properties the fields of the topic (`speed_mech_rad_s` on `/motor/1`, …) and `t_s`; schemas
/// named by `schema_prefix`; LZ4-compressed chunks of [`MCAP_CHUNK_BYTES`] with message and chunk
/// indexes and a summary; and the Metadata record [`MCAP_METADATA_NAME`] with
/// [`RunOutput::metadata`].
pub fn write_mcap(path: &Path, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    mcap_messages(path, run, schema_prefix).map_err(|e| match e {
        mcap::McapError::Io(source) => EngineError::Io { path: path.to_path_buf(), action: "write", source },
        other => EngineError::Mcap { path: path.to_path_buf(), message: other.to_string() },
    })
}

fn mcap_messages(path: &Path, run: &RunOutput, schema_prefix: &str) -> mcap::McapResult<()> {
    let trace = &run.trace;
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Lz4))
        .chunk_size(Some(MCAP_CHUNK_BYTES))
        .profile("")
        .create(BufWriter::new(File::create(path)?))?;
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
                let v = if v.is_finite() { v } else { 0.0 };
                // The bytes of `"field":<serde_json::Number>` (whose Display is zmij's), without
                // the formatting machinery.
                buf.push(b'"');
                buf.extend_from_slice(fields[i].as_bytes());
                buf.extend_from_slice(b"\":");
                buf.extend_from_slice(num.format_finite(v).as_bytes());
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

/// Writes a registry run's outputs into `dir` (created if needed): `config.toml` (the effective
/// config: `--config DIR/config.toml` reproduces the run), `metrics.json` (the run's own text, in
/// the metric types' field order), `trace.csv` and `trace.mcap`.
pub fn write_run(dir: &Path, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    std::fs::create_dir_all(dir).at(dir, "create output directory")?;
    for (name, text) in [("config.toml", &run.config), ("metrics.json", &run.metrics_json)] {
        let path = dir.join(name);
        std::fs::write(&path, text).at(&path, "write")?;
    }
    write_csv(&dir.join("trace.csv"), &run.trace)?;
    write_mcap(&dir.join("trace.mcap"), run, schema_prefix)?;
    Ok(())
}
