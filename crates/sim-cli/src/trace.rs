//! Recorded signals: every control-period sample is hashed (the digest), a decimated copy is kept.

use sha2::{Digest, Sha256};

/// One recorded signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Column name, with its unit as suffix (e.g. `speed_mech_rad_s`).
    pub name: &'static str,
    /// SI unit string.
    pub unit: &'static str,
    /// MCAP topic the signal is published on.
    pub topic: &'static str,
}

/// Shorthand constructor.
pub const fn sig(name: &'static str, unit: &'static str, topic: &'static str) -> Signal {
    Signal { name, unit, topic }
}

/// A trace: the signal list, the kept (decimated) rows column-wise, and the running digest of the
/// full-resolution rows.
#[derive(Clone)]
pub struct Trace {
    signals: Vec<Signal>,
    columns: Vec<Vec<f64>>,
    log_time_ns: Vec<u64>,
    decimation: u64,
    rows_seen: u64,
    hasher: Sha256,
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
            signals,
            log_time_ns: Vec::new(),
            decimation: decimation.max(1),
            rows_seen: 0,
            hasher,
        }
    }

    /// Records one full-resolution row at `t_ns` (integer nanoseconds). Every row enters the digest
    /// as little-endian f64 bytes; every `decimation`-th row is kept.
    #[inline]
    pub fn record(&mut self, t_ns: u64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.signals.len());
        let mut buf = [0u8; 8 * 64];
        for chunk in row.chunks(64) {
            for (i, v) in chunk.iter().enumerate() {
                buf[8 * i..8 * i + 8].copy_from_slice(&v.to_le_bytes());
            }
            self.hasher.update(&buf[..8 * chunk.len()]);
        }
        if self.rows_seen.is_multiple_of(self.decimation) {
            for (c, v) in self.columns.iter_mut().zip(row) {
                c.push(*v);
            }
            self.log_time_ns.push(t_ns);
        }
        self.rows_seen += 1;
    }

    /// sha256 (hex) of the full-resolution trace so far.
    pub fn digest(&self) -> String {
        let out = self.hasher.clone().finalize();
        out.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Signals.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }
    /// Kept columns, in signal order.
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.columns
    }
    /// Column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.signals.iter().position(|s| s.name == name).map(|i| self.columns[i].as_slice())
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
