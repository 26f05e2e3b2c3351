//! The inputs of an externally controlled run, kept so that a snapshot can be serialised as
//! "config + inputs" and rebuilt exactly by replay. Cloning the log is O(1) (a shared, persistent
//! list), so snapshots stay cheap however long the run.

use super::Action;
use crate::error::{Result, config_err};
use pmsm::SwitchState;
use std::sync::Arc;

/// One input of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// The first half of a control step ran (the observation at t_k was taken) before the inputs
    /// that follow; logged only then (an action implies it otherwise).
    Observe,
    /// Test 1: the second half of a step with this action (`None`: built-in decision).
    Act(Option<Action>),
    /// Test 2: the second half of a step with one switch state per inverter.
    Act2(Option<[SwitchState; 2]>),
    /// Speed reference override (Ω* [rad/s] on Test 1, v* [m/s] on Test 2).
    SpeedRef(Option<f64>),
    /// Load torque override [N·m] (Test 1).
    Load(Option<f64>),
    /// Steering override δ [rad] (Test 2).
    Steering(Option<f64>),
    /// The trace was switched off.
    TraceOff,
    /// One whole built-in control step (`Test1Sim::step` / `Test2Sim::step`).
    Step,
}

struct Node {
    ev: Event,
    /// Consecutive repeats of `ev` (run-length; ≥ 1).
    count: u64,
    prev: Option<Arc<Node>>,
}

/// A persistent list of [`Event`]s (newest first internally), run-length encoded.
#[derive(Clone, Default)]
pub struct EventLog {
    head: Option<Arc<Node>>,
    len: u64,
}

impl EventLog {
    /// Appends an event (merged with an equal last one when that node is not shared).
    pub fn push(&mut self, ev: Event) {
        self.len += 1;
        if let Some(h) = self.head.as_mut()
            && h.ev == ev
            && let Some(n) = Arc::get_mut(h)
        {
            n.count += 1;
            return;
        }
        let prev = self.head.take();
        self.head = Some(Arc::new(Node { ev, count: 1, prev }));
    }

    /// Appends `n` equal events.
    pub fn push_n(&mut self, ev: Event, n: u64) {
        if n == 0 {
            return;
        }
        self.push(ev);
        let extra = n - 1;
        if let Some(h) = self.head.as_mut().and_then(Arc::get_mut) {
            h.count += extra;
            self.len += extra;
        } else {
            for _ in 0..extra {
                self.push(ev);
            }
        }
    }

    /// Number of events.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True if no event was recorded.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The events, oldest first.
    pub fn events(&self) -> Vec<Event> {
        let mut runs = Vec::new();
        let mut cur = self.head.as_deref();
        while let Some(n) = cur {
            runs.push((n.ev, n.count));
            cur = n.prev.as_deref();
        }
        let mut out = Vec::with_capacity(self.len as usize);
        for (ev, count) in runs.into_iter().rev() {
            out.extend(std::iter::repeat_n(ev, count as usize));
        }
        out
    }

    /// The log as bytes: little-endian u64 words, run-length encoded, every f64 as its bits
    /// (exact). Inverse: [`Self::decode`].
    pub fn encode(&self) -> Vec<u8> {
        let mut runs = Vec::new();
        let mut cur = self.head.as_deref();
        while let Some(n) = cur {
            runs.push((n.ev, n.count));
            cur = n.prev.as_deref();
        }
        let mut w: Vec<u64> = vec![MAGIC, runs.len() as u64];
        let opt = |w: &mut Vec<u64>, x: Option<f64>| match x {
            None => w.extend([0, 0]),
            Some(v) => w.extend([1, v.to_bits()]),
        };
        for (ev, count) in runs.into_iter().rev() {
            w.push(count);
            match ev {
                Event::Observe => w.push(0),
                Event::Act(None) => w.push(1),
                Event::Act(Some(Action::Switch(s))) => w.extend([2, s.0 as u64]),
                Event::Act(Some(Action::Duties(d))) => {
                    w.extend([3, d[0].to_bits(), d[1].to_bits(), d[2].to_bits()])
                }
                Event::Act2(None) => w.push(4),
                Event::Act2(Some([a, b])) => w.extend([5, a.0 as u64, b.0 as u64]),
                Event::SpeedRef(x) => {
                    w.push(6);
                    opt(&mut w, x)
                }
                Event::Load(x) => {
                    w.push(7);
                    opt(&mut w, x)
                }
                Event::Steering(x) => {
                    w.push(8);
                    opt(&mut w, x)
                }
                Event::TraceOff => w.push(9),
                Event::Step => w.push(10),
            }
        }
        w.iter().flat_map(|x| x.to_le_bytes()).collect()
    }

    /// Reads [`Self::encode`]'s bytes (typed error on anything else).
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let bad = || config_err("snapshot", "not an evtraction input log");
        if !bytes.len().is_multiple_of(8) {
            return Err(bad());
        }
        let w: Vec<u64> =
            bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        let mut it = w.into_iter();
        let mut next = || it.next().ok_or_else(bad);
        if next()? != MAGIC {
            return Err(bad());
        }
        let runs = next()?;
        let mut log = Self::default();
        for _ in 0..runs {
            let count = next()?;
            let tag = next()?;
            let opt = |n: &mut dyn FnMut() -> Result<u64>| -> Result<Option<f64>> {
                let (flag, bits) = (n()?, n()?);
                Ok((flag == 1).then(|| f64::from_bits(bits)))
            };
            let sw = |x: u64| if x <= 7 { Ok(SwitchState(x as u8)) } else { Err(bad()) };
            let ev = match tag {
                0 => Event::Observe,
                1 => Event::Act(None),
                2 => Event::Act(Some(Action::Switch(sw(next()?)?))),
                3 => {
                    let d = [f64::from_bits(next()?), f64::from_bits(next()?), f64::from_bits(next()?)];
                    Event::Act(Some(Action::duties(d)?))
                }
                4 => Event::Act2(None),
                5 => Event::Act2(Some([sw(next()?)?, sw(next()?)?])),
                6 => Event::SpeedRef(opt(&mut next)?),
                7 => Event::Load(opt(&mut next)?),
                8 => Event::Steering(opt(&mut next)?),
                9 => Event::TraceOff,
                10 => Event::Step,
                _ => return Err(bad()),
            };
            if count == 0 {
                return Err(bad());
            }
            // A fresh node per run (the merge in `push` would join equal neighbours anyway).
            let prev = log.head.take();
            log.head = Some(Arc::new(Node { ev, count, prev }));
            log.len += count;
        }
        Ok(log)
    }
}

/// First word of an encoded log ("EVTLOG01").
const MAGIC: u64 = u64::from_le_bytes(*b"EVTLOG01");

impl Drop for EventLog {
    /// Unlinks the list iteratively (a long run would otherwise drop recursively).
    fn drop(&mut self) {
        let mut cur = self.head.take();
        while let Some(n) = cur {
            match Arc::try_unwrap(n) {
                Ok(mut node) => cur = node.prev.take(),
                Err(_) => break,
            }
        }
    }
}
