//! Outputs that cannot lie: every file of a run is written under a temporary name in the output
//! directory and renamed into place when the whole run is written; `metrics.json` comes last,
//! after the `run.json` marker (status `complete`, digest, version, the files of the run).
//!
//! - A failed or interrupted run (an error, a full disk, SIGINT/SIGTERM with [`signals`]
//!   installed) removes its temporary files and leaves no `metrics.json`.
//! - The files of the previous run that its `run.json` lists and the new run does not write are
//!   removed when the new run completes; nothing else in the directory is touched.
//! - Temporary names are unique per process and file, and the commit (the renames) holds an
//!   exclusive lock on the directory itself (`flock`), so two runs into one directory never interleave:
//!   the directory ends with one run's complete set of files.

use crate::error::{EngineError, IoContext, Result};
use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the marker a complete run leaves in its directory.
pub const RUN_MARKER: &str = "run.json";
/// Name of the file written last.
pub const METRICS: &str = "metrics.json";

/// SIGINT/SIGTERM handling for a command-line shell: outside output writing a signal ends the
/// process at once (exit 130, nothing half-written exists); while a [`Transaction`] is open it
/// only raises a flag, which the writers check between blocks and before every rename, so the
/// run stops, removes its temporary files and writes no `metrics.json`.
pub mod signals {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

    static INTERRUPTED: AtomicBool = AtomicBool::new(false);
    static WRITING: AtomicUsize = AtomicUsize::new(0);

    /// Whether SIGINT or SIGTERM arrived during output writing.
    pub fn interrupted() -> bool {
        INTERRUPTED.load(Ordering::SeqCst)
    }

    pub(super) fn enter() {
        WRITING.fetch_add(1, Ordering::SeqCst);
    }

    pub(super) fn leave() {
        WRITING.fetch_sub(1, Ordering::SeqCst);
    }

    #[cfg(unix)]
    extern "C" fn on_signal(_: libc::c_int) {
        if WRITING.load(Ordering::SeqCst) == 0 {
            // SAFETY: `_exit` is async-signal-safe; no output is open, so nothing is left behind.
            unsafe { libc::_exit(130) }
        }
        INTERRUPTED.store(true, Ordering::SeqCst);
    }

    /// Installs the handler for SIGINT and SIGTERM (Unix; elsewhere a no-op). For the CLI only:
    /// a library embedded in another program (Python) leaves the signals alone.
    pub fn install() {
        #[cfg(unix)]
        // SAFETY: the handler only touches atomics and calls `_exit`, both async-signal-safe.
        unsafe {
            let h = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::signal(libc::SIGINT, h);
            libc::signal(libc::SIGTERM, h);
        }
    }
}

/// `run.json`: what a complete run leaves beside its files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunMarker {
    /// Always `"complete"` (a run that did not complete leaves no marker).
    pub status: String,
    /// Scenario (or command) name.
    pub scenario: String,
    /// sha256 of the trace, when the run has one.
    pub digest: Option<String>,
    /// Engine version.
    pub engine_version: String,
    /// Git commit of the engine's build.
    pub git_commit: String,
    /// The files the run wrote, in writing order (`metrics.json` last when present).
    pub files: Vec<String>,
}

impl RunMarker {
    /// The marker of a run of `scenario` with trace digest `digest`.
    pub fn new(scenario: &str, digest: Option<&str>) -> Self {
        Self {
            status: "complete".into(),
            scenario: scenario.into(),
            digest: digest.map(str::to_string),
            engine_version: crate::VERSION.into(),
            git_commit: crate::GIT_COMMIT.into(),
            files: Vec::new(),
        }
    }
}

/// Creates `dir` (and its parents) and checks that a file can be created in it, before any
/// simulation runs: "cannot create output directory DIR: …" or "cannot write into output
/// directory DIR: …".
pub fn check_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir).at(dir, "create output directory")?;
    let probe = temp_path(dir, "probe");
    let r = OpenOptions::new().write(true).create_new(true).open(&probe).and_then(|mut f| f.write_all(b"x"));
    let _ = fs::remove_file(&probe);
    r.at(dir, "write into output directory")
}

static SEQ: AtomicU64 = AtomicU64::new(0);

/// `DIR/.NAME.<pid>.<seq>.tmp`: unique per process and call, hidden, never a final name.
fn temp_path(dir: &Path, name: &str) -> PathBuf {
    let seq = SEQ.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{}.{seq}.tmp", std::process::id()))
}

/// A final file name: plain, in the directory itself (no separators, no `..`, not hidden).
fn plain_name(name: &str) -> bool {
    !name.is_empty() && !name.starts_with('.') && !name.contains(['/', '\\']) && name != RUN_MARKER
}

/// The writer a [`Transaction`] hands out: a file under its temporary name that fails once the
/// run is interrupted, or (a seam for tests) after a number of bytes, as a full disk does.
pub struct Guarded<W> {
    inner: W,
    budget: Option<u64>,
}

const INTERRUPTED_MSG: &str = "interrupted by a signal";

impl<W: Write> Write for Guarded<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if signals::interrupted() {
            return Err(io::Error::other(INTERRUPTED_MSG));
        }
        if let Some(b) = &mut self.budget {
            if *b == 0 {
                // ENOSPC, as the kernel reports a full disk.
                return Err(io::Error::from_raw_os_error(28));
            }
            let n = (buf.len() as u64).min(*b) as usize;
            let n = self.inner.write(&buf[..n])?;
            *b -= n as u64;
            return Ok(n);
        }
        self.inner.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Seek> Seek for Guarded<W> {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// A file of a [`Transaction`] created under its temporary name ([`Transaction::open`]), not yet
/// written.
pub struct OpenFile {
    w: Guarded<BufWriter<File>>,
    final_path: PathBuf,
    dir: PathBuf,
}

impl OpenFile {
    /// Writes the file with `write` (buffered; flushed and synced to disk before it counts as
    /// written). The error names the final path; after a signal it is [`EngineError::Interrupted`].
    pub fn write(
        mut self,
        write: impl FnOnce(&mut Guarded<BufWriter<File>>) -> io::Result<()>,
    ) -> Result<()> {
        let r = write(&mut self.w).and_then(|()| self.w.flush());
        let r = r.and_then(|()| self.w.inner.get_ref().sync_all());
        match r {
            Err(_) if signals::interrupted() => Err(EngineError::Interrupted { path: self.dir }),
            r => r.at(&self.final_path, "write"),
        }
    }

    /// The final path of the file (what its errors name).
    pub fn path(&self) -> &Path {
        &self.final_path
    }
}

/// One run's files, written under temporary names and committed together (see the module).
pub struct Transaction {
    dir: PathBuf,
    /// (final name, temporary path), in writing order.
    files: Vec<(String, PathBuf)>,
    fault_after_bytes: Option<u64>,
    open: bool,
}

impl Transaction {
    /// Starts writing a run into `dir` (created if needed and checked writable).
    pub fn begin(dir: &Path) -> Result<Self> {
        check_dir(dir)?;
        Ok(Self::open_in(dir))
    }

    /// Starts writing into `dir` as it is (not created: a lone file into a missing directory
    /// fails naming the file, "cannot write DIR/FILE: not found").
    pub fn begin_existing(dir: &Path) -> Self {
        Self::open_in(dir)
    }

    fn open_in(dir: &Path) -> Self {
        signals::enter();
        Self { dir: dir.to_path_buf(), files: Vec::new(), fault_after_bytes: None, open: true }
    }

    /// Test seam: every file written from now on fails with ENOSPC ("No space left on device")
    /// after `bytes` bytes, as on a full disk.
    pub fn inject_write_fault(&mut self, bytes: u64) {
        self.fault_after_bytes = Some(bytes);
    }

    /// The output directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes file `name` of the run under a temporary name with `write` (buffered; flushed and
    /// synced to disk before it counts as written). The error names the final path.
    pub fn file(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut Guarded<BufWriter<File>>) -> io::Result<()>,
    ) -> Result<()> {
        self.open(name)?.write(write)
    }

    /// Creates file `name` of the run under its temporary name and hands it out to be written
    /// with [`OpenFile::write`], which needs no access to the transaction: several files can be
    /// written at once, on different threads. The transaction owns the temporary name from here
    /// on (removed on an error or a drop, renamed by the commit), whether or not it is written: a
    /// file opened and never written is committed empty.
    pub fn open(&mut self, name: &str) -> Result<OpenFile> {
        assert!(plain_name(name), "output names are plain file names");
        let final_path = self.dir.join(name);
        let tmp = temp_path(&self.dir, name);
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp).at(&final_path, "write")?;
        self.files.push((name.to_string(), tmp));
        Ok(OpenFile {
            w: Guarded { inner: BufWriter::with_capacity(1 << 16, file), budget: self.fault_after_bytes },
            final_path,
            dir: self.dir.clone(),
        })
    }

    /// Writes file `name` with the bytes `text`.
    pub fn text(&mut self, name: &str, text: &str) -> Result<()> {
        self.file(name, |w| w.write_all(text.as_bytes()))
    }

    fn check_signal(&self) -> Result<()> {
        if signals::interrupted() {
            return Err(EngineError::Interrupted { path: self.dir.clone() });
        }
        Ok(())
    }

    /// Renames the written files into place (a lone output file such as a weights document or a
    /// `compare.json` written on its own: no marker).
    pub fn commit_single(mut self) -> Result<()> {
        while !self.files.is_empty() {
            self.check_signal()?;
            let (name, tmp) = self.files.remove(0);
            let target = self.dir.join(&name);
            let r = fs::rename(&tmp, &target);
            if r.is_err() {
                let _ = fs::remove_file(&tmp);
            }
            r.at(&target, "rename into place")?;
        }
        Ok(())
    }

    /// Puts the run's files in place: under the directory lock, removes the previous
    /// `metrics.json` and `run.json`, renames every file but `metrics.json`, removes the files
    /// the previous run's marker lists that this run did not write, writes `run.json`, and
    /// renames `metrics.json` last. On any error or a signal the remaining temporary files are
    /// removed and no `metrics.json` is left.
    pub fn commit(mut self, mut marker: RunMarker) -> Result<()> {
        self.check_signal()?;
        let _lock = DirLock::acquire(&self.dir)?;
        let marker_path = self.dir.join(RUN_MARKER);
        let previous: Option<RunMarker> =
            fs::read_to_string(&marker_path).ok().and_then(|t| serde_json::from_str(&t).ok());
        for name in [METRICS, RUN_MARKER] {
            let p = self.dir.join(name);
            match fs::remove_file(&p) {
                Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e).at(&p, "remove the previous"),
                _ => {}
            }
        }
        // metrics.json last.
        self.files.sort_by_key(|(n, _)| n == METRICS);
        marker.files = self.files.iter().map(|(n, _)| n.clone()).collect();
        let metrics = match self.files.last() {
            Some((n, _)) if n == METRICS => self.files.pop(),
            _ => None,
        };
        while !self.files.is_empty() {
            self.check_signal()?;
            let (name, tmp) = self.files.remove(0);
            let r = fs::rename(&tmp, self.dir.join(&name));
            if r.is_err() {
                let _ = fs::remove_file(&tmp);
            }
            r.at(&self.dir.join(&name), "rename into place")?;
        }
        if let Some(prev) = previous {
            for name in prev.files.iter().filter(|n| plain_name(n) && !marker.files.contains(n)) {
                let p = self.dir.join(name);
                if fs::symlink_metadata(&p).is_ok_and(|m| m.is_file()) {
                    fs::remove_file(&p).at(&p, "remove the stale")?;
                }
            }
        }
        let json = serde_json::to_string_pretty(&marker).expect("marker serialises") + "\n";
        let tmp = temp_path(&self.dir, RUN_MARKER);
        self.files.push((RUN_MARKER.into(), tmp.clone()));
        fs::write(&tmp, json).at(&marker_path, "write")?;
        self.check_signal()?;
        fs::rename(&tmp, &marker_path).at(&marker_path, "rename into place")?;
        self.files.clear();
        if let Some((name, tmp)) = metrics {
            self.files.push((name.clone(), tmp.clone()));
            let target = self.dir.join(&name);
            let r =
                self.check_signal().and_then(|()| fs::rename(&tmp, &target).at(&target, "rename into place"));
            if let Err(e) = r {
                // No marker that says complete without its metrics.
                let _ = fs::remove_file(&marker_path);
                return Err(e);
            }
            self.files.clear();
        }
        #[cfg(unix)]
        if let Ok(d) = File::open(&self.dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for Transaction {
    fn drop(&mut self) {
        for (_, tmp) in self.files.drain(..) {
            let _ = fs::remove_file(tmp);
        }
        if self.open {
            self.open = false;
            signals::leave();
        }
    }
}

/// Exclusive advisory lock on the output directory itself (Unix `flock` on the directory's
/// descriptor: no lock file is left; released when dropped or when the process dies). Elsewhere
/// only the unique temporary names apply.
struct DirLock {
    _file: File,
}

impl DirLock {
    fn acquire(dir: &Path) -> Result<Self> {
        let file = File::open(dir).at(dir, "open for locking")?;
        #[cfg(unix)]
        {
            use std::os::fd::AsRawFd;
            // SAFETY: a valid open descriptor; flock has no memory effects.
            let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) };
            if rc != 0 {
                return Err(io::Error::last_os_error()).at(dir, "lock");
            }
        }
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("evtraction-atomic-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_committed_run_has_its_files_the_marker_and_metrics_and_nothing_else() {
        let d = scratch("commit");
        let mut t = Transaction::begin(&d).unwrap();
        t.text("metrics.json", "{}\n").unwrap();
        t.text("trace.csv", "a\n1\n").unwrap();
        t.commit(RunMarker::new("test1", Some("abc"))).unwrap();
        assert_eq!(names(&d), ["metrics.json", "run.json", "trace.csv"]);
        let m: RunMarker = serde_json::from_str(&fs::read_to_string(d.join("run.json")).unwrap()).unwrap();
        assert_eq!((m.status.as_str(), m.digest.as_deref()), ("complete", Some("abc")));
        assert_eq!(m.files, ["trace.csv", "metrics.json"]);
        // The next run replaces trace.csv, drops what only the previous run wrote (old.csv), and
        // leaves a file no run.json lists alone.
        fs::write(d.join("mine.txt"), "keep").unwrap();
        let mut t = Transaction::begin(&d).unwrap();
        t.text("old.csv", "x").unwrap();
        t.text("metrics.json", "{}").unwrap();
        t.commit(RunMarker::new("test1", None)).unwrap();
        let mut t = Transaction::begin(&d).unwrap();
        t.text("trace.csv", "b").unwrap();
        t.text("metrics.json", "{\"new\": 1}").unwrap();
        t.commit(RunMarker::new("test1", None)).unwrap();
        assert_eq!(names(&d), ["metrics.json", "mine.txt", "run.json", "trace.csv"]);
        assert_eq!(fs::read_to_string(d.join("trace.csv")).unwrap(), "b");
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_full_disk_leaves_no_metrics_and_no_temporary_file() {
        let d = scratch("full");
        let mut t = Transaction::begin(&d).unwrap();
        t.inject_write_fault(100);
        t.text("config.toml", "short").unwrap();
        let e = t.file("trace.csv", |w| (0..1000).try_for_each(|i| writeln!(w, "{i}"))).unwrap_err();
        let s = e.to_string();
        assert!(s.contains("cannot write") && s.contains("trace.csv") && s.contains("No space left"), "{s}");
        drop(t);
        assert!(names(&d).is_empty(), "{:?}", names(&d));
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_dropped_transaction_leaves_the_previous_run_whole() {
        let d = scratch("drop");
        let mut t = Transaction::begin(&d).unwrap();
        t.text("metrics.json", "old").unwrap();
        t.commit(RunMarker::new("x", None)).unwrap();
        let mut t = Transaction::begin(&d).unwrap();
        t.text("metrics.json", "new").unwrap();
        drop(t);
        assert_eq!(fs::read_to_string(d.join("metrics.json")).unwrap(), "old");
        assert_eq!(names(&d), ["metrics.json", "run.json"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_unwritable_directory_is_named() {
        let d = scratch("notdir");
        fs::create_dir_all(&d).unwrap();
        let f = d.join("file");
        fs::write(&f, "").unwrap();
        let e = check_dir(&f.join("out")).unwrap_err().to_string();
        assert!(e.starts_with("cannot create output directory") && e.contains("file/out"), "{e}");
        fs::remove_dir_all(&d).unwrap();
    }
}
