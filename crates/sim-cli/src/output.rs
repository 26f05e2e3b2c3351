//! Writers: `config.toml` (the effective config), `metrics.json`, `trace.csv` (units in the
//! column names) and `trace.mcap` (JSON messages with a JSON Schema per channel, `log_time` in ns —
//! what Foxglove reads — in LZ4-compressed chunks with a chunk index and summary, plus one
//! `evtraction` Metadata record: config, engine version, git commit, digest).
//!
//! Every file is written through [`atomic`]: under a temporary name, renamed when complete, with
//! `metrics.json` last and a `run.json` marker; an error names the file and what was being done.

use crate::atomic::{self, OpenFile, RunMarker, Transaction};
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
    // Rows are gathered into blocks of about 64 KiB and written at once.
    let mut block = Vec::with_capacity(1 << 17);
    for r in 0..trace.len() {
        for (c, col) in cols.iter().enumerate() {
            if c > 0 {
                block.push(b',');
            }
            crate::floatfmt::push_lower_exp(&mut block, col[r]);
        }
        block.push(b'\n');
        if block.len() >= 1 << 16 {
            f.write_all(&block)?;
            block.clear();
        }
    }
    f.write_all(&block)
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
    let ((), r) = mcap_with(t.open(name)?, run, schema_prefix, two_cores(), || ());
    r
}

/// Whether the machine has a second core for [`mcap_with`]'s encoding thread.
fn two_cores() -> bool {
    std::thread::available_parallelism().is_ok_and(|n| n.get() > 1)
}

/// Rows whose JSON messages are encoded together and handed to the MCAP writer at once.
const MCAP_BATCH_ROWS: usize = 128;
/// Batches in flight before the encoding thread waits for the writer (bounds the memory).
const MCAP_BATCHES_IN_FLIGHT: usize = 4;

/// The channels of a trace's MCAP, one per topic in order of first appearance: the topic and, for
/// each of its signals and `t_s` in signal order, the signal's index and the bytes before its
/// value (`{"field":` for the first, `,"field":` for the others).
struct McapLayout<'a> {
    trace: &'a Trace,
    channels: Vec<Channel>,
}

/// A channel of [`McapLayout`]: the topic and, per property, the signal index and its key bytes.
type Channel = (&'static str, Vec<(usize, Vec<u8>)>);

/// Consecutive JSON messages: their bytes one after the other and where each ends.
#[derive(Default)]
struct Batch {
    bytes: Vec<u8>,
    ends: Vec<usize>,
}

impl<'a> McapLayout<'a> {
    fn new(trace: &'a Trace) -> Self {
        let mut channels: Vec<Channel> = Vec::new();
        for s in trace.signals() {
            if !channels.iter().any(|(t, _)| *t == s.topic) {
                let keys = (trace.signals().iter().enumerate())
                    .filter(|(_, x)| x.topic == s.topic || x.name == "t_s")
                    .enumerate()
                    .map(|(n, (i, x))| {
                        (i, format!("{}\"{}\":", if n == 0 { '{' } else { ',' }, x.field).into())
                    })
                    .collect();
                channels.push((s.topic, keys));
            }
        }
        Self { trace, channels }
    }

    /// The messages of the kept rows `rows`, row by row, one per channel in channel order: the
    /// bytes of `{"field":<serde_json::Number>,…}` (whose Display is zmij's) without the
    /// formatting machinery; a non-finite value is `null`, never a number.
    fn encode(&self, rows: std::ops::Range<usize>) -> Batch {
        let cols = self.trace.columns();
        let mut b = Batch {
            bytes: Vec::with_capacity(rows.len() * cols.len() * 32),
            ends: Vec::with_capacity(rows.len() * self.channels.len()),
        };
        let mut num = zmij::Buffer::new();
        for r in rows {
            for (_, keys) in &self.channels {
                for (i, key) in keys {
                    b.bytes.extend_from_slice(key);
                    let v = cols[*i][r];
                    if v.is_finite() {
                        b.bytes.extend_from_slice(num.format_finite(v).as_bytes());
                    } else {
                        b.bytes.extend_from_slice(b"null");
                    }
                }
                b.bytes.push(b'}');
                b.ends.push(b.bytes.len());
            }
        }
        b
    }
}

/// Writes the MCAP of `run` into `f` with its JSON messages encoded on a second thread, which
/// then runs `after` (the CSV of a run: encoding the messages and the CSV on one thread while
/// the MCAP writer compresses on the other balances the two cores). On one core, or if the
/// thread cannot be started, `after` runs first and the messages are encoded inline (`parallel`
/// false: one thread). The bytes of the file are the same either way. A panic in `after` is
/// passed on.
fn mcap_with<T: Send>(
    f: OpenFile,
    run: &RunOutput,
    schema_prefix: &str,
    parallel: bool,
    after: impl FnOnce() -> T + Send,
) -> (T, Result<()>) {
    let layout = McapLayout::new(&run.trace);
    let rows = run.trace.len();
    let batches = (0..rows).step_by(MCAP_BATCH_ROWS).map(|r| r..(r + MCAP_BATCH_ROWS).min(rows));
    let after = std::sync::Mutex::new(Some(after));
    // `after` runs exactly once, by whichever path below runs; the mutex is never poisoned (the
    // closure runs outside the lock).
    let run_after = || after.lock().ok().and_then(|mut f| f.take()).map(|f| f()).expect("runs once");
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(MCAP_BATCHES_IN_FLIGHT);
        let (layout, run_after, batches2) = (&layout, &run_after, batches.clone());
        let encoder = move || {
            for rows in batches2 {
                // A closed channel: the writer failed and needs no more messages.
                if tx.send(layout.encode(rows)).is_err() {
                    break;
                }
            }
            drop(tx);
            run_after()
        };
        let spawned = if parallel {
            std::thread::Builder::new().name("trace-encode".into()).spawn_scoped(s, encoder).ok()
        } else {
            None
        };
        match spawned {
            Some(h) => {
                let r = mcap_into(f, run, schema_prefix, layout, rx.into_iter());
                (h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)), r)
            }
            None => {
                let x = run_after();
                (x, mcap_into(f, run, schema_prefix, layout, batches.map(|rows| layout.encode(rows))))
            }
        }
    })
}

/// Writes the MCAP of `run` into a file of a transaction from the messages `batches` (every kept
/// row's, in order); a writer error that is not an I/O error is [`EngineError::Mcap`] naming the
/// file.
fn mcap_into(
    f: OpenFile,
    run: &RunOutput,
    schema_prefix: &str,
    layout: &McapLayout,
    batches: impl Iterator<Item = Batch>,
) -> Result<()> {
    let path = f.path().to_path_buf();
    let mut err = None;
    let r = f.write(|w| {
        mcap_messages(w, run, schema_prefix, layout, batches).map_err(|e| match e {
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

fn mcap_messages<W: Write + Seek>(
    w: W,
    run: &RunOutput,
    schema_prefix: &str,
    layout: &McapLayout,
    batches: impl Iterator<Item = Batch>,
) -> mcap::McapResult<()> {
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
    let mut ids = Vec::with_capacity(layout.channels.len());
    for (topic, _) in &layout.channels {
        let name = format!("{schema_prefix}{}", topic.trim_start_matches('/').replace('/', "."));
        let schema = schema_for(trace, topic, &name);
        let sid = w.add_schema(&name, "jsonschema", schema.as_bytes())?;
        ids.push(w.add_channel(sid, topic, "json", &BTreeMap::new())?);
    }
    let times = trace.log_time_ns();
    let mut written = 0;
    for b in batches {
        let mut start = 0;
        for &end in &b.ends {
            let r = written / ids.len();
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ids[written % ids.len()],
                    sequence: r as u32,
                    log_time: times[r],
                    publish_time: times[r],
                },
                &b.bytes[start..end],
            )?;
            start = end;
            written += 1;
        }
    }
    if written != times.len() * ids.len() {
        return Err(mcap::McapError::Io(std::io::Error::other("the message encoder stopped early")));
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
///
/// `trace.csv` and `trace.mcap` are encoded and written at the same time (see [`mcap_with`]);
/// their bytes do not depend on it. If both fail, the error is `trace.csv`'s, as when they were
/// written one after the other.
pub fn write_run_in(t: Transaction, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    write_run_on(t, run, schema_prefix, two_cores())
}

fn write_run_on(mut t: Transaction, run: &RunOutput, schema_prefix: &str, parallel: bool) -> Result<()> {
    t.text("config.toml", &run.config)?;
    let csv = t.open("trace.csv")?;
    let mcap = t.open("trace.mcap")?;
    let (csv, mcap) =
        mcap_with(mcap, run, schema_prefix, parallel, || csv.write(|w| csv_rows(w, &run.trace)));
    csv?;
    mcap?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("evtraction-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    fn short_run() -> RunOutput {
        let config = "[scenario]\nt_end_s = 0.01\nwindow_pre_s = [0.004, 0.005]\nwindow_post_s = [0.008, 0.01]\n\
                      [output]\ndecimation = 1\n";
        crate::scenario::run("test1", config, &[]).unwrap()
    }

    /// The files of a run are the same bytes whether the MCAP messages and the CSV are encoded on
    /// a second thread or inline, in batches or not, and `write_mcap` writes the same MCAP.
    #[test]
    fn outputs_are_the_same_bytes_on_one_thread_and_on_two() {
        let run = short_run();
        assert!(run.trace.len() > 2 * MCAP_BATCH_ROWS, "several batches: {}", run.trace.len());
        let (one, two) = (scratch("one"), scratch("two"));
        write_run_on(Transaction::begin(&one).unwrap(), &run, "evtraction.test1.", false).unwrap();
        write_run_on(Transaction::begin(&two).unwrap(), &run, "evtraction.test1.", true).unwrap();
        for name in ["config.toml", "trace.csv", "trace.mcap", "run.json", "metrics.json"] {
            let (a, b) = (fs::read(one.join(name)).unwrap(), fs::read(two.join(name)).unwrap());
            assert!(a == b, "{name} differs");
        }
        write_mcap(&one.join("alone.mcap"), &run, "evtraction.test1.").unwrap();
        assert!(fs::read(one.join("alone.mcap")).unwrap() == fs::read(two.join("trace.mcap")).unwrap());
        let text = String::from_utf8(fs::read(two.join("trace.csv")).unwrap()).unwrap();
        assert_eq!(text.lines().count(), run.trace.len() + 1);
        for d in [one, two] {
            fs::remove_dir_all(d).unwrap();
        }
    }

    /// When both trace files fail (a full disk), the error names `trace.csv`, on one thread and on
    /// two, and nothing is left behind.
    #[test]
    fn a_full_disk_names_the_csv_on_one_thread_and_on_two() {
        let run = short_run();
        for parallel in [false, true] {
            let d = scratch(&format!("full-{parallel}"));
            let mut t = Transaction::begin(&d).unwrap();
            t.inject_write_fault(3_000);
            let e = write_run_on(t, &run, "evtraction.test1.", parallel).unwrap_err().to_string();
            assert!(
                e.starts_with("cannot write") && e.contains("trace.csv") && e.contains("No space"),
                "{e}"
            );
            assert_eq!(fs::read_dir(&d).unwrap().count(), 0, "{parallel}");
            fs::remove_dir_all(d).unwrap();
        }
    }
}
