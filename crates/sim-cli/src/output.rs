//! Writers: `config.toml` (the effective config), `metrics.json`, `trace.csv` (units in the
//! column names) and `trace.mcap` (JSON messages with a JSON Schema per channel, `log_time` in ns —
//! what Foxglove reads — in LZ4-compressed chunks with a chunk index and summary, plus one
//! `evtraction` Metadata record: config, engine version, git commit, digest).
//!
//! Every file is written through [`atomic`]: under a temporary name, renamed when complete, with
//! `metrics.json` last and a `run.json` marker; an error names the file and what was being done.

use crate::atomic::{self, OpenFile, RunMarker, Transaction};
use crate::encode;
use crate::error::{EngineError, Result};
use crate::scenario::RunOutput;
use crate::trace::Trace;
use serde::Serialize;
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
    f.write_all(&encode::csv_header(trace.signals()))?;
    // Rows are gathered into blocks of about 64 KiB and written at once.
    let mut block = Vec::with_capacity(1 << 17);
    trace.for_each_kept_row(|_, row| -> std::io::Result<()> {
        encode::csv_line(&mut block, row);
        if block.len() >= 1 << 16 {
            f.write_all(&block)?;
            block.clear();
        }
        Ok(())
    })?;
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

pub use encode::MCAP_METADATA_NAME;

/// Writes a run's trace as MCAP (atomically, see [`write_file`]): one channel per topic of the
/// trace's signals, each message's properties the fields of the topic (`speed_mech_rad_s` on
/// `/motor/1`, …) and `t_s`, a non-finite value as JSON `null` (never a number it is not);
/// schemas named by `schema_prefix`; LZ4-compressed chunks with message and chunk indexes and a
/// summary; and, after the messages, the Metadata record [`MCAP_METADATA_NAME`] with
/// [`RunOutput::metadata`].
pub fn write_mcap(path: &Path, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    let (dir, name) = split_path(path)?;
    let mut t = Transaction::begin_existing(dir);
    mcap_into(t.open(name)?, run, schema_prefix)?;
    t.commit_single()
}

/// Whether the machine has a second core for writing the CSV and the MCAP at the same time.
fn two_cores() -> bool {
    std::thread::available_parallelism().is_ok_and(|n| n.get() > 1)
}

/// Encodes and writes the MCAP of `run` into a file of a transaction; a writer error that is not
/// an I/O error is [`EngineError::Mcap`] naming the file.
fn mcap_into(f: OpenFile, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    let path = f.path().to_path_buf();
    let mut err = None;
    let r = f.write(|w| {
        mcap_rows(w, run, schema_prefix).map_err(|e| match e {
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

fn mcap_rows<W: Write + Seek>(w: W, run: &RunOutput, schema_prefix: &str) -> mcap::McapResult<()> {
    let trace = &run.trace;
    let mut m = encode::McapWriter::new(w, trace.signals(), schema_prefix)?;
    trace.for_each_kept_row(|t, row| m.row(t, row))?;
    m.finish(run.metadata())?;
    Ok(())
}

/// Runs `a` on a second thread while `b` runs on this one when `parallel` (and the thread can
/// be started), else `a` then `b`; a panic in `a` is passed on.
fn both<A: Send, B>(parallel: bool, a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B) -> (A, B) {
    if !parallel {
        let x = a();
        return (x, b());
    }
    // `a` runs exactly once, on whichever path below runs; the mutex is never poisoned (the
    // closure runs outside the lock).
    let a = std::sync::Mutex::new(Some(a));
    let run_a = || a.lock().ok().and_then(|mut f| f.take()).map(|f| f()).expect("runs once");
    std::thread::scope(|s| {
        match std::thread::Builder::new().name("trace-csv".into()).spawn_scoped(s, run_a) {
            Ok(h) => {
                let y = b();
                (h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)), y)
            }
            Err(_) => {
                let x = run_a();
                (x, b())
            }
        }
    })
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
/// `trace.csv` and `trace.mcap` are written at the same time on two cores: from memory when the
/// trace encoded them while the run went on (a CLI run, `Scenario::run_for_outputs`), else
/// encoded now; their bytes are the same either way. If both fail, the error is `trace.csv`'s,
/// as when they were written one after the other.
pub fn write_run_in(t: Transaction, run: &RunOutput, schema_prefix: &str) -> Result<()> {
    write_run_on(t, run, schema_prefix, two_cores())
}

fn write_run_on(mut t: Transaction, run: &RunOutput, schema_prefix: &str, parallel: bool) -> Result<()> {
    t.text("config.toml", &run.config)?;
    let csv = t.open("trace.csv")?;
    let mcap = t.open("trace.mcap")?;
    let streamed = run.trace.take_outputs(run.metadata()).filter(|enc| enc.rows == run.trace.len());
    let (csv, mcap) = match streamed {
        // Encoded while the run went on: written from memory.
        Some(enc) => {
            let path = mcap.path().to_path_buf();
            both(
                parallel,
                || csv.write(|w| w.write_all(&enc.csv)),
                || match &enc.mcap {
                    Ok(bytes) => mcap.write(|w| w.write_all(bytes)),
                    Err(message) => Err(EngineError::Mcap { path, message: message.clone() }),
                },
            )
        }
        // Not streamed: encoded now.
        None => {
            both(parallel, || csv.write(|w| csv_rows(w, &run.trace)), || mcap_into(mcap, run, schema_prefix))
        }
    };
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

    /// A 0.02 s Test 1 keeping every row (1 000 rows).
    const SHORT: &str = "[scenario]\nt_end_s = 0.02\nwindow_pre_s = [0.008, 0.01]\nwindow_post_s = [0.016, 0.02]\n\
                         [output]\ndecimation = 1\n";

    fn short_run() -> RunOutput {
        crate::scenario::run("test1", SHORT, &[]).unwrap()
    }

    /// The files of a run are the same bytes whether they were encoded while the run went on
    /// (on the trace's worker thread, several blocks of rows) or after it, on a second thread or
    /// inline, and `write_mcap` writes the same MCAP.
    #[test]
    fn outputs_are_the_same_bytes_streamed_or_not_on_one_thread_and_on_two() {
        let run = short_run();
        let streamed = crate::scenario::find("test1").unwrap().run_for_outputs(SHORT, &[], None).unwrap();
        assert!(
            run.trace.len() > 2 * crate::trace::STREAM_BLOCK_ROWS,
            "several blocks of rows: {}",
            run.trace.len()
        );
        if std::thread::available_parallelism().is_ok_and(|n| n.get() > 1) {
            assert!(streamed.trace.is_streaming_outputs(), "a CLI run streams its outputs on two cores");
        }
        let dirs = [scratch("one"), scratch("two"), scratch("streamed-one"), scratch("streamed-two")];
        write_run_on(Transaction::begin(&dirs[0]).unwrap(), &run, "evtraction.test1.", false).unwrap();
        write_run_on(Transaction::begin(&dirs[1]).unwrap(), &run, "evtraction.test1.", true).unwrap();
        // The streamed run's files come from memory once; written again, they are encoded anew.
        write_run_on(Transaction::begin(&dirs[2]).unwrap(), &streamed, "evtraction.test1.", false).unwrap();
        assert!(streamed.trace.take_outputs(streamed.metadata()).is_none(), "taken once");
        write_run_on(Transaction::begin(&dirs[3]).unwrap(), &streamed, "evtraction.test1.", true).unwrap();
        for name in ["config.toml", "trace.csv", "trace.mcap", "run.json", "metrics.json"] {
            let a = fs::read(dirs[0].join(name)).unwrap();
            for d in &dirs[1..] {
                assert!(a == fs::read(d.join(name)).unwrap(), "{name} differs in {}", d.display());
            }
        }
        write_mcap(&dirs[0].join("alone.mcap"), &run, "evtraction.test1.").unwrap();
        assert!(
            fs::read(dirs[0].join("alone.mcap")).unwrap() == fs::read(dirs[1].join("trace.mcap")).unwrap()
        );
        let text = String::from_utf8(fs::read(dirs[1].join("trace.csv")).unwrap()).unwrap();
        assert_eq!(text.lines().count(), run.trace.len() + 1);
        for d in dirs {
            fs::remove_dir_all(d).unwrap();
        }
    }

    /// When both trace files fail (a full disk), the error names `trace.csv`, on one thread and on
    /// two, encoded after the run or written from memory, and nothing is left behind.
    #[test]
    fn a_full_disk_names_the_csv_on_one_thread_and_on_two() {
        for streamed in [false, true] {
            for parallel in [false, true] {
                let run = if streamed {
                    crate::scenario::find("test1").unwrap().run_for_outputs(SHORT, &[], None).unwrap()
                } else {
                    short_run()
                };
                let d = scratch(&format!("full-{parallel}-{streamed}"));
                let mut t = Transaction::begin(&d).unwrap();
                t.inject_write_fault(3_000);
                let e = write_run_on(t, &run, "evtraction.test1.", parallel).unwrap_err().to_string();
                assert!(
                    e.starts_with("cannot write") && e.contains("trace.csv") && e.contains("No space"),
                    "{e}"
                );
                assert_eq!(fs::read_dir(&d).unwrap().count(), 0, "{parallel} {streamed}");
                fs::remove_dir_all(d).unwrap();
            }
        }
    }
}
