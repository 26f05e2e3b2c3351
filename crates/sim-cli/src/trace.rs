//! Recorded signals: every control-period sample is hashed (the digest), a decimated copy is kept.
//!
//! The digest is the sha256 of the column names (each followed by a zero byte) and then of every
//! full-resolution row as little-endian f64 bytes. Hashing that stream costs about as much as a
//! third of the simulation itself, so it runs on a worker thread ([`StreamDigest`]): the step loop
//! only copies the row's bytes into a block and hands full blocks over. sha256 is a function of the
//! byte stream alone, so the digest is the same bits whichever thread computes it, and whatever
//! the block size.

use crate::encode::{Encoded, OutputEncoder};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, mpsc};
use std::thread;

/// Bytes gathered before a block is handed to the hashing thread.
const BLOCK_BYTES: usize = 1 << 16;
/// Blocks in flight before the step loop waits for the hashing thread (bounds the memory).
const BLOCKS_IN_FLIGHT: usize = 8;

enum Msg {
    /// Hash these bytes (the buffer comes back on the recycle channel).
    Bytes(Vec<u8>),
    /// Reply with the hasher state after the bytes so far followed by these.
    State(Vec<u8>, mpsc::Sender<Sha256>),
    /// From now on, encode the output files with this.
    Outputs(Box<OutputEncoder>),
    /// Kept rows to encode: values row-major, times [ns].
    Rows(Vec<f64>, Vec<u64>),
    /// Reply with the encoded files, the MCAP finished with this Metadata (`None` if no
    /// encoder is running); the encoder is gone afterwards.
    Finish(BTreeMap<String, String>, mpsc::Sender<Option<Encoded>>),
}

/// Running sha256 of a byte stream, computed on a worker thread where the machine has more than one
/// core (inline otherwise, or if the thread cannot be started).
struct StreamDigest {
    pending: Vec<u8>,
    mode: Mode,
}

enum Mode {
    Inline(Sha256),
    Worker {
        tx: mpsc::SyncSender<Msg>,
        recycled: Mutex<mpsc::Receiver<Vec<u8>>>,
        handle: thread::JoinHandle<()>,
    },
}

impl StreamDigest {
    fn new(state: Sha256) -> Self {
        let parallel = thread::available_parallelism().map(|n| n.get() > 1).unwrap_or(false);
        let mode = if parallel {
            Self::spawn(state.clone()).unwrap_or(Mode::Inline(state))
        } else {
            Mode::Inline(state)
        };
        Self { pending: Vec::with_capacity(BLOCK_BYTES + 1024), mode }
    }

    fn spawn(mut hasher: Sha256) -> Option<Mode> {
        let (tx, rx) = mpsc::sync_channel::<Msg>(BLOCKS_IN_FLIGHT);
        let (back_tx, recycled) = mpsc::channel::<Vec<u8>>();
        let handle = thread::Builder::new()
            .name("trace-digest".into())
            .spawn(move || {
                let mut outputs: Option<Box<OutputEncoder>> = None;
                while let Ok(msg) = rx.recv() {
                    match msg {
                        Msg::Bytes(mut b) => {
                            hasher.update(&b);
                            b.clear();
                            let _ = back_tx.send(b);
                        }
                        Msg::State(tail, reply) => {
                            let mut h = hasher.clone();
                            h.update(&tail);
                            let _ = reply.send(h);
                        }
                        Msg::Outputs(enc) => outputs = Some(enc),
                        Msg::Rows(values, times) => {
                            if let Some(enc) = &mut outputs {
                                enc.rows(&values, &times);
                            }
                        }
                        Msg::Finish(metadata, reply) => {
                            let _ = reply.send(outputs.take().map(|enc| enc.finish(metadata)));
                        }
                    }
                }
            })
            .ok()?;
        Some(Mode::Worker { tx, recycled: Mutex::new(recycled), handle })
    }

    /// Hands the pending bytes to the hasher.
    #[cold]
    fn ship(&mut self) {
        match &mut self.mode {
            Mode::Inline(h) => {
                h.update(&self.pending);
                self.pending.clear();
            }
            Mode::Worker { tx, recycled, .. } => {
                let reused = recycled.get_mut().ok().and_then(|r| r.try_recv().ok());
                let next = reused.unwrap_or_else(|| Vec::with_capacity(BLOCK_BYTES + 1024));
                let full = core::mem::replace(&mut self.pending, next);
                // The worker only stops when this side hangs up (in `drop`).
                tx.send(Msg::Bytes(full)).expect("trace digest worker stopped");
            }
        }
    }

    /// The hasher state after every byte so far.
    fn state(&self) -> Sha256 {
        match &self.mode {
            Mode::Inline(h) => {
                let mut h = h.clone();
                h.update(&self.pending);
                h
            }
            Mode::Worker { tx, .. } => {
                let (reply, answer) = mpsc::channel();
                tx.send(Msg::State(self.pending.clone(), reply)).expect("trace digest worker stopped");
                answer.recv().expect("trace digest worker stopped")
            }
        }
    }
}

impl Clone for StreamDigest {
    /// An inline hasher clones inline (no thread, the pending bytes copied); a worker's clone
    /// starts its own worker from the state after every byte so far.
    fn clone(&self) -> Self {
        match &self.mode {
            Mode::Inline(h) => Self { pending: self.pending.clone(), mode: Mode::Inline(h.clone()) },
            Mode::Worker { .. } => Self::new(self.state()),
        }
    }
}

impl Drop for StreamDigest {
    fn drop(&mut self) {
        if let Mode::Worker { tx, handle, .. } =
            core::mem::replace(&mut self.mode, Mode::Inline(Sha256::new()))
        {
            // Hanging up ends the worker's loop.
            drop(tx);
            let _ = handle.join();
        }
    }
}

/// One recorded signal: a `field` of a `topic`.
///
/// The unique column name (CSV header, [`Trace::column`], the Python dict, the digest) is the field
/// alone on a single-instance topic (`speed_mech_rad_s` on `/motor`, `vx_m_s` on `/vehicle`) and
/// `"<topic without the leading slash>.<field>"` on an instanced one (`motor/1.speed_mech_rad_s`),
/// i.e. the Foxglove message path minus its leading slash. MCAP messages carry the field alone, so
/// one layout serves every instance of a topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Unique column name, with its unit as suffix (e.g. `speed_mech_rad_s`, `motor/1.fz_n`).
    pub name: &'static str,
    /// Field name within the topic's messages (e.g. `fz_n`); equal to `name` on single-instance
    /// topics.
    pub field: &'static str,
    /// SI unit string.
    pub unit: &'static str,
    /// MCAP topic the signal is published on.
    pub topic: &'static str,
}

/// Shorthand constructor of a signal on a single-instance topic (column name = field).
pub const fn sig(name: &'static str, unit: &'static str, topic: &'static str) -> Signal {
    Signal { name, field: name, unit, topic }
}

/// A fixed-layout trace row: named `f64` fields written into a row slice in declaration order.
/// Declared with [`trace_row!`], which also gives the row's [`Signal`]s.
pub trait TraceRow {
    /// Number of columns.
    const LEN: usize;
    /// Writes the fields into `out[..LEN]` in declaration order.
    fn write(&self, out: &mut [f64]);
}

/// Writes [`TraceRow`]s one after the other into a full row, so no column offset is written by
/// hand; [`RowCursor::finish`] checks that the row was filled exactly.
pub struct RowCursor<'a> {
    out: &'a mut [f64],
    at: usize,
}

impl<'a> RowCursor<'a> {
    /// Starts at column 0 of `out`.
    #[inline]
    pub fn new(out: &'a mut [f64]) -> Self {
        Self { out, at: 0 }
    }
    /// Writes `row` at the cursor and advances past it.
    #[inline]
    pub fn put<R: TraceRow>(&mut self, row: &R) {
        row.write(&mut self.out[self.at..self.at + R::LEN]);
        self.at += R::LEN;
    }
    /// Asserts (debug builds) that every column was written.
    #[inline]
    pub fn finish(self) {
        debug_assert_eq!(self.at, self.out.len(), "trace row not filled");
    }
}

/// The signal lists of several [`TraceRow`]s, concatenated at compile time into one list of `N`
/// (a wrong `N` fails the build when used in a `const`).
pub const fn concat_signals<const N: usize>(parts: &[&[Signal]]) -> [Signal; N] {
    let mut out = [sig("", "", ""); N];
    let (mut p, mut n) = (0, 0);
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            assert!(n < N, "more signals than columns");
            out[n] = parts[p][i];
            n += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(n == N, "fewer signals than columns");
    out
}

/// Declares a trace row struct with one `f64` field per signal and its [`Signal`] list in one place.
///
/// ```
/// evtraction::trace_row! {
///     /// One wheel.
///     pub struct WheelRow in ["wheel/1", "wheel/2"] {
///         /// Normal load.
///         fz_n: "N",
///     }
/// }
/// assert_eq!(WheelRow::SIGNALS[1][0].name, "wheel/2.fz_n");
/// assert_eq!(WheelRow::SIGNALS[1][0].field, "fz_n");
/// assert_eq!(WheelRow::SIGNALS[1][0].topic, "/wheel/2");
/// ```
///
/// * `struct Name on "/topic" { field: "unit", … }`: a single-instance topic; `Name::SIGNALS` is a
///   `[Signal; LEN]` whose column names are the field names.
/// * `struct Name in ["topic/1", "topic/2", …] { … }`: an instanced topic (`/topic/1`, …);
///   `Name::SIGNALS` is one `[Signal; LEN]` per instance, column names `topic/1.field`.
/// * `struct Name { field: "unit" on "/topic", … }`: single-instance topics named per field.
///
/// Either form implements [`TraceRow`] (`write` in declaration order).
#[macro_export]
macro_rules! trace_row {
    (@struct $(#[$m:meta])* $vis:vis $name:ident { $( $(#[$fm:meta])* $f:ident : $unit:literal ),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        $vis struct $name {
            $( $(#[$fm])* #[doc = concat!("Unit: ", $unit, ".")] pub $f: f64, )+
        }
        impl $crate::trace::TraceRow for $name {
            const LEN: usize = [$(stringify!($f)),+].len();
            #[inline]
            fn write(&self, out: &mut [f64]) {
                let v = [$(self.$f),+];
                out.copy_from_slice(&v);
            }
        }
    };
    (@instance $inst:literal [$($f:ident : $unit:literal),+]) => {
        [$( $crate::trace::Signal {
            name: concat!($inst, ".", stringify!($f)),
            field: stringify!($f),
            unit: $unit,
            topic: concat!("/", $inst),
        } ),+]
    };
    (@instances $name:ident [$($inst:literal),+] $fields:tt) => {
        impl $name {
            /// The signals of each instance, in declaration order.
            pub const SIGNALS: [[$crate::trace::Signal; <$name as $crate::trace::TraceRow>::LEN];
                [$($inst),+].len()] = [$( $crate::trace_row!(@instance $inst $fields) ),+];
        }
    };
    ($(#[$m:meta])* $vis:vis struct $name:ident on $topic:literal {
        $( $(#[$fm:meta])* $f:ident : $unit:literal ),+ $(,)?
    }) => {
        $crate::trace_row!(@struct $(#[$m])* $vis $name { $( $(#[$fm])* $f : $unit ),+ });
        impl $name {
            /// The signals, in declaration order.
            pub const SIGNALS: [$crate::trace::Signal; <$name as $crate::trace::TraceRow>::LEN] =
                [$( $crate::trace::sig(stringify!($f), $unit, $topic) ),+];
        }
    };
    ($(#[$m:meta])* $vis:vis struct $name:ident {
        $( $(#[$fm:meta])* $f:ident : $unit:literal on $topic:literal ),+ $(,)?
    }) => {
        $crate::trace_row!(@struct $(#[$m])* $vis $name { $( $(#[$fm])* $f : $unit ),+ });
        impl $name {
            /// The signals, in declaration order.
            pub const SIGNALS: [$crate::trace::Signal; <$name as $crate::trace::TraceRow>::LEN] =
                [$( $crate::trace::sig(stringify!($f), $unit, $topic) ),+];
        }
    };
    ($(#[$m:meta])* $vis:vis struct $name:ident in [$($inst:literal),+ $(,)?] {
        $( $(#[$fm:meta])* $f:ident : $unit:literal ),+ $(,)?
    }) => {
        $crate::trace_row!(@struct $(#[$m])* $vis $name { $( $(#[$fm])* $f : $unit ),+ });
        $crate::trace_row!(@instances $name [$($inst),+] [$($f : $unit),+]);
    };
}

/// A trace: the signal list, the kept (decimated) rows column-wise, and the running digest of the
/// full-resolution rows.
pub struct Trace {
    signals: std::sync::Arc<[Signal]>,
    columns: Vec<Vec<f64>>,
    log_time_ns: Vec<u64>,
    decimation: u64,
    rows_seen: u64,
    hasher: StreamDigest,
    /// Recording switched off ([`Trace::disabled`]).
    off: bool,
    /// Kept rows not yet handed to the worker's output encoder (row-major values, times), while
    /// the trace streams its outputs ([`Trace::stream_outputs`]).
    stream: Option<(Vec<f64>, Vec<u64>)>,
    /// The streamed outputs were taken ([`Trace::take_outputs`]): no more rows go to the encoder.
    outputs_taken: AtomicBool,
}

/// Kept rows handed to the output encoder at once.
pub(crate) const STREAM_BLOCK_ROWS: usize = 256;
/// Most kept values (rows × columns) a trace encodes in memory while the run goes on (about
/// 44 bytes each in the two files' buffers, i.e. at most ≈ 370 MB); a longer trace's files are
/// encoded when written, in 64 KiB blocks. Test 2 at its default decimation keeps 2.4·10⁶.
const STREAM_MAX_VALUES: u64 = 1 << 23;

impl Clone for Trace {
    /// A copy of the rows and the digest so far; a copy does not stream its outputs (they are
    /// encoded when written).
    fn clone(&self) -> Self {
        Self {
            signals: self.signals.clone(),
            columns: self.columns.clone(),
            log_time_ns: self.log_time_ns.clone(),
            decimation: self.decimation,
            rows_seen: self.rows_seen,
            hasher: self.hasher.clone(),
            off: self.off,
            stream: None,
            outputs_taken: AtomicBool::new(false),
        }
    }
}

impl Trace {
    /// New trace keeping every `decimation`-th row (≥ 1).
    pub fn new(signals: Vec<Signal>, decimation: u64) -> Self {
        let mut hasher = Sha256::new();
        for s in &signals {
            hasher.update(s.name.as_bytes());
            hasher.update([0u8]);
        }
        Self {
            columns: vec![Vec::new(); signals.len()],
            signals: signals.into(),
            log_time_ns: Vec::new(),
            decimation: decimation.max(1),
            rows_seen: 0,
            hasher: StreamDigest::new(hasher),
            off: false,
            stream: None,
            outputs_taken: AtomicBool::new(false),
        }
    }

    /// A trace that records nothing: [`Self::record`] returns at once, no row is kept or hashed,
    /// [`Self::columns`] is empty and [`Self::digest`] is the empty string (no hashing thread is
    /// started; a clone is cheap).
    pub fn disabled(signals: Vec<Signal>) -> Self {
        Self {
            columns: Vec::new(),
            signals: signals.into(),
            log_time_ns: Vec::new(),
            decimation: 1,
            rows_seen: 0,
            hasher: StreamDigest { pending: Vec::new(), mode: Mode::Inline(Sha256::new()) },
            off: true,
            stream: None,
            outputs_taken: AtomicBool::new(false),
        }
    }

    /// True unless built by [`Self::disabled`].
    pub fn is_recording(&self) -> bool {
        !self.off
    }

    /// Records one full-resolution row at `t_ns` (integer nanoseconds). Every row enters the digest
    /// as little-endian f64 bytes; every `decimation`-th row is kept.
    #[inline]
    pub fn record(&mut self, t_ns: u64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.signals.len());
        if self.off {
            return;
        }
        let mut buf = [0u8; 8 * 32];
        for chunk in row.chunks(32) {
            for (b, v) in buf.chunks_exact_mut(8).zip(chunk) {
                b.copy_from_slice(&v.to_le_bytes());
            }
            self.hasher.pending.extend_from_slice(&buf[..8 * chunk.len()]);
        }
        if self.hasher.pending.len() >= BLOCK_BYTES {
            self.hasher.ship();
        }
        if self.rows_seen.is_multiple_of(self.decimation) {
            for (c, v) in self.columns.iter_mut().zip(row) {
                c.push(*v);
            }
            self.log_time_ns.push(t_ns);
            if let Some((values, times)) = &mut self.stream
                && !self.outputs_taken.load(Ordering::Relaxed)
            {
                values.extend_from_slice(row);
                times.push(t_ns);
                if times.len() >= STREAM_BLOCK_ROWS {
                    self.ship_rows();
                }
            }
        }
        self.rows_seen += 1;
    }

    /// From now on, encodes `trace.csv` and `trace.mcap` (MCAP schema names under
    /// `schema_prefix`) while the run goes on, the rows kept so far first, for a run of
    /// `rows_total` full-resolution rows in all. The kept rows go in blocks to the worker thread
    /// that hashes the digest, which encodes them into memory ([`OutputEncoder`]);
    /// [`crate::output::write_run`] then writes the files from memory. One worker for both keeps
    /// the run at two busy threads. Nothing where recording is off, the digest is hashed inline
    /// (one core) or the trace would keep more than [`STREAM_MAX_VALUES`] values: the files are
    /// then encoded when written, to the same bytes.
    pub(crate) fn stream_outputs(&mut self, schema_prefix: &str, rows_total: u64) {
        let Mode::Worker { tx, .. } = &self.hasher.mode else { return };
        let kept = rows_total.max(self.rows_seen).div_ceil(self.decimation);
        if self.off
            || self.stream.is_some()
            || kept.saturating_mul(self.columns.len() as u64) > STREAM_MAX_VALUES
        {
            return;
        }
        let enc = OutputEncoder::new(&self.signals, schema_prefix, kept as usize);
        if tx.send(Msg::Outputs(Box::new(enc))).is_err() {
            return;
        }
        let mut values = Vec::with_capacity(STREAM_BLOCK_ROWS.max(self.len()) * self.columns.len());
        let Ok(()) = self.for_each_kept_row(|_, row| {
            values.extend_from_slice(row);
            Ok::<(), core::convert::Infallible>(())
        });
        self.stream = Some((values, self.log_time_ns.clone()));
        self.ship_rows();
    }

    /// Calls `f` with the time [ns] and the values of every kept row, in order (one buffer,
    /// refilled); stops at the first error.
    pub(crate) fn for_each_kept_row<E>(
        &self,
        mut f: impl FnMut(u64, &[f64]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut row = vec![0.0; self.columns.len()];
        for (r, &t) in self.log_time_ns.iter().enumerate() {
            for (x, c) in row.iter_mut().zip(&self.columns) {
                *x = c[r];
            }
            f(t, &row)?;
        }
        Ok(())
    }

    /// Whether the output files are being encoded while the run goes on (a CLI run,
    /// [`crate::scenario::Scenario::run_for_outputs`]), until they are taken to be written.
    pub fn is_streaming_outputs(&self) -> bool {
        self.stream.is_some() && !self.outputs_taken.load(Ordering::Relaxed)
    }

    /// Hands the kept rows gathered for the output encoder to the worker.
    #[cold]
    fn ship_rows(&mut self) {
        let cols = self.columns.len();
        let (Some((values, times)), Mode::Worker { tx, .. }) = (&mut self.stream, &self.hasher.mode) else {
            return;
        };
        let values = core::mem::replace(values, Vec::with_capacity(STREAM_BLOCK_ROWS * cols));
        let times = core::mem::replace(times, Vec::with_capacity(STREAM_BLOCK_ROWS));
        tx.send(Msg::Rows(values, times)).expect("trace digest worker stopped");
    }

    /// The output files encoded while the run went on, finished with the MCAP Metadata
    /// `metadata`; `None` if the trace did not stream them or they were taken already (once
    /// taken, no more rows go to the encoder). The caller checks [`Encoded::rows`] against
    /// [`Self::len`] before using them.
    pub(crate) fn take_outputs(&self, metadata: BTreeMap<String, String>) -> Option<Encoded> {
        let ((values, times), Mode::Worker { tx, .. }) = (self.stream.as_ref()?, &self.hasher.mode) else {
            return None;
        };
        if self.outputs_taken.swap(true, Ordering::Relaxed) {
            return None;
        }
        // The rows of the last, partial block (copied: the trace stays as it is).
        tx.send(Msg::Rows(values.clone(), times.clone())).ok()?;
        let (reply, answer) = mpsc::channel();
        tx.send(Msg::Finish(metadata, reply)).ok()?;
        answer.recv().ok()?
    }

    /// sha256 (hex) of the full-resolution trace so far.
    pub fn digest(&self) -> String {
        if self.off {
            return String::new();
        }
        let out = self.hasher.state().finalize();
        out.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Signals.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }
    /// Kept columns, in signal order (none if [`Self::disabled`]).
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.columns
    }
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.signals.iter().position(|s| s.name == name)?;
        Some(self.columns.get(i).map_or(&[][..], |c| c.as_slice()))
    }
    /// log_time of each kept row [ns].
    pub fn log_time_ns(&self) -> &[u64] {
        &self.log_time_ns
    }
    /// Number of full-resolution rows recorded.
    pub fn rows_seen(&self) -> u64 {
        self.rows_seen
    }
    /// Number of kept rows.
    pub fn len(&self) -> usize {
        self.log_time_ns.len()
    }
    /// True if no row was kept.
    pub fn is_empty(&self) -> bool {
        self.log_time_ns.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(names: &[&str], rows: &[Vec<f64>]) -> String {
        let mut h = Sha256::new();
        for n in names {
            h.update(n.as_bytes());
            h.update([0u8]);
        }
        for r in rows {
            for v in r {
                h.update(v.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The digest is sha256 of the byte stream, whether it is hashed inline or on the worker, across
    /// many block hand-overs, mid-run and after a clone that goes on separately.
    #[test]
    fn digest_is_sha256_of_the_stream_in_both_modes_and_through_clones() {
        let signals = vec![sig("a_m", "m", "/x"), sig("b_s", "s", "/x"), sig("c_v", "V", "/y")];
        let names: Vec<&str> = signals.iter().map(|s| s.name).collect();
        let rows: Vec<Vec<f64>> = (0..9_000)
            .map(|k| vec![k as f64 * 0.1, -(k as f64) * 0.37, f64::from_bits(k * 0x9e37_79b9)])
            .collect();
        for worker in [false, true] {
            let mut t = Trace::new(signals.clone(), 7);
            if !worker {
                let state = t.hasher.state();
                t.hasher = StreamDigest { pending: Vec::new(), mode: Mode::Inline(state) };
            }
            for (k, r) in rows.iter().enumerate().take(5_000) {
                t.record(k as u64, r);
            }
            assert_eq!(t.digest(), reference(&names, &rows[..5_000]), "mid-run, worker {worker}");
            let mut fork = t.clone();
            for (k, r) in rows.iter().enumerate().skip(5_000) {
                t.record(k as u64, r);
            }
            assert_eq!(t.digest(), reference(&names, &rows), "end, worker {worker}");
            fork.record(0, &rows[0]);
            let mut forked_rows = rows[..5_000].to_vec();
            forked_rows.push(rows[0].clone());
            assert_eq!(fork.digest(), reference(&names, &forked_rows), "fork, worker {worker}");
            assert_eq!(t.rows_seen(), 9_000);
            assert_eq!(t.len(), 9_000usize.div_ceil(7));
        }
    }

    /// Streaming started after rows were kept gives the files of the whole trace: the same bytes as
    /// encoding it afterwards (several blocks, a partial last one); they are taken once; a
    /// streaming trace dropped without taking them shuts its worker down.
    #[test]
    fn streamed_outputs_started_mid_run_are_the_files_of_the_whole_trace() {
        let signals = vec![sig("t_s", "s", "/x"), sig("a_m", "m", "/x"), sig("b_v", "V", "/y")];
        let rows: Vec<[f64; 3]> = (0..3_000)
            .map(|k| {
                [
                    k as f64 * 1e-3,
                    numerics::gateway::sin(k as f64 * 0.37),
                    if k == 7 { f64::NAN } else { -(k as f64) },
                ]
            })
            .collect();
        let mut t = Trace::new(signals.clone(), 3);
        if !matches!(t.hasher.mode, Mode::Worker { .. }) {
            return; // one core: nothing streams (the files are encoded when written)
        }
        for (k, r) in rows.iter().enumerate().take(1_000) {
            t.record(k as u64 * 1_000_000, r);
        }
        t.stream_outputs("evtraction.x.", rows.len() as u64);
        assert!(t.is_streaming_outputs());
        for (k, r) in rows.iter().enumerate().skip(1_000) {
            t.record(k as u64 * 1_000_000, r);
        }
        let meta: BTreeMap<String, String> = [("k".to_string(), "v".to_string())].into();
        let enc = t.take_outputs(meta.clone()).expect("streamed");
        assert!(!t.is_streaming_outputs() && t.take_outputs(meta.clone()).is_none(), "taken once");
        assert_eq!(enc.rows, t.len());
        // The same files encoded from the kept columns.
        let mut csv = crate::encode::CsvText::new(&signals);
        let mut mcap =
            crate::encode::McapWriter::new(std::io::Cursor::new(Vec::new()), &signals, "evtraction.x.")
                .unwrap();
        t.for_each_kept_row(|time, row| {
            csv.row(row);
            mcap.row(time, row)
        })
        .unwrap();
        assert!(enc.csv == csv.into_bytes(), "csv");
        assert!(enc.mcap.unwrap() == mcap.finish(meta).unwrap().into_inner(), "mcap");
        // Dropped while streaming, nothing taken: the worker stops (the test would hang otherwise).
        let mut u = Trace::new(signals, 1);
        u.stream_outputs("evtraction.x.", 600);
        for (k, r) in rows.iter().enumerate().take(600) {
            u.record(k as u64, r);
        }
        drop(u);
    }
}
