//! The inputs of an externally controlled run, kept so that a snapshot can be serialised as
//! "config + inputs" and rebuilt exactly by replay. Cloning the log is O(1) (a shared, persistent
//! list), so snapshots stay cheap however long the run.

use super::{Action, Action2};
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
    /// Test 2: the second half of a step with one action for the two inverters.
    Act2(Option<Action2>),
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

/// A block of runs of the log (oldest first) and the older blocks.
struct Chunk {
    /// (event, consecutive repeats ≥ 1), oldest first; at most [`CHUNK_RUNS`].
    runs: Vec<(Event, u64)>,
    prev: Option<Arc<Chunk>>,
}

/// Runs per chunk: a step appends to the newest chunk in place while no snapshot shares it, so a
/// run of varied actions allocates once per this many steps instead of once per step.
const CHUNK_RUNS: usize = 256;

/// A persistent list of [`Event`]s, run-length encoded, in chunks (newest chunk first
/// internally). Cloning shares every chunk (O(1)); an append to a chunk a clone shares starts a
/// new chunk, so a clone never sees later events.
#[derive(Clone, Default)]
pub struct EventLog {
    head: Option<Arc<Chunk>>,
    len: u64,
}

impl EventLog {
    /// Appends an event (merged with an equal last one when that chunk is not shared).
    #[inline]
    pub fn push(&mut self, ev: Event) {
        self.push_run(ev, 1, true);
    }

    /// Appends `n` equal events.
    pub fn push_n(&mut self, ev: Event, n: u64) {
        if n > 0 {
            self.push_run(ev, n, true);
        }
    }

    /// Appends a run of `n ≥ 1` events `ev`, merged into an equal last run if `merge` and the
    /// newest chunk is not shared.
    fn push_run(&mut self, ev: Event, n: u64, merge: bool) {
        self.len += n;
        if let Some(c) = self.head.as_mut().and_then(Arc::get_mut) {
            if merge
                && let Some(last) = c.runs.last_mut()
                && last.0 == ev
            {
                last.1 += n;
                return;
            }
            if c.runs.len() < CHUNK_RUNS {
                c.runs.push((ev, n));
                return;
            }
        }
        // A new chunk holds its whole capacity from the start (growing it by doubling copied
        // each run about twice).
        let prev = self.head.take();
        let mut runs = Vec::with_capacity(CHUNK_RUNS);
        runs.push((ev, n));
        self.head = Some(Arc::new(Chunk { runs, prev }));
    }

    /// Number of events.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True if no event was recorded.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The runs, oldest first.
    fn runs(&self) -> Vec<(Event, u64)> {
        let mut chunks = Vec::new();
        let mut cur = self.head.as_deref();
        while let Some(c) = cur {
            chunks.push(&c.runs);
            cur = c.prev.as_deref();
        }
        chunks.into_iter().rev().flatten().copied().collect()
    }

    /// The events, oldest first.
    pub fn events(&self) -> Vec<Event> {
        let mut out = Vec::with_capacity(self.len as usize);
        for (ev, count) in self.runs() {
            out.extend(std::iter::repeat_n(ev, count as usize));
        }
        out
    }

    /// The log as bytes: little-endian u64 words, run-length encoded, every f64 as its bits
    /// (exact). Inverse: [`Self::decode`].
    pub fn encode(&self) -> Vec<u8> {
        let runs = self.runs();
        let mut w: Vec<u64> = vec![MAGIC, runs.len() as u64];
        let opt = |w: &mut Vec<u64>, x: Option<f64>| match x {
            None => w.extend([0, 0]),
            Some(v) => w.extend([1, v.to_bits()]),
        };
        for (ev, count) in runs {
            w.push(count);
            match ev {
                Event::Observe => w.push(0),
                Event::Act(None) => w.push(1),
                Event::Act(Some(Action::Switch(s))) => w.extend([2, s.0 as u64]),
                Event::Act(Some(Action::Duties(d))) => {
                    w.extend([3, d[0].to_bits(), d[1].to_bits(), d[2].to_bits()])
                }
                Event::Act2(None) => w.push(4),
                Event::Act2(Some(Action2::Switch([a, b]))) => w.extend([5, a.0 as u64, b.0 as u64]),
                Event::Act2(Some(Action2::Duties(d))) => {
                    w.push(11);
                    w.extend(d.iter().flatten().map(|x| x.to_bits()));
                }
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
                5 => Event::Act2(Some(Action2::Switch([sw(next()?)?, sw(next()?)?]))),
                11 => {
                    let mut d = [[0.0; 3]; 2];
                    for x in d.iter_mut().flatten() {
                        *x = f64::from_bits(next()?);
                    }
                    Event::Act2(Some(Action2::duties(d)?))
                }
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
            // The runs as encoded (not merged: the encoding round-trips).
            log.push_run(ev, count, false);
        }
        Ok(log)
    }
}

/// First word of an encoded log ("EVTLOG01").
const MAGIC: u64 = u64::from_le_bytes(*b"EVTLOG01");

impl Drop for EventLog {
    /// Unlinks the chunks iteratively (a long run would otherwise drop recursively).
    fn drop(&mut self) {
        let mut cur = self.head.take();
        while let Some(c) = cur {
            match Arc::try_unwrap(c) {
                Ok(mut chunk) => cur = chunk.prev.take(),
                Err(_) => break,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_do_not_see_later_events_and_the_encoding_round_trips() {
        let mut log = EventLog::default();
        let mut snaps = Vec::new();
        for k in 0..1_000u64 {
            log.push(Event::Act(Some(Action::Switch(SwitchState((k % 7) as u8)))));
            if k % 3 == 0 {
                log.push(Event::Step);
                log.push(Event::Step);
            }
            if k % 97 == 0 {
                snaps.push((log.clone(), log.events()));
            }
        }
        log.push_n(Event::SpeedRef(Some(1.5)), 4);
        assert_eq!(log.len(), log.events().len() as u64);
        for (s, want) in &snaps {
            assert_eq!(&s.events(), want);
            assert_eq!(s.len(), want.len() as u64);
        }
        let back = EventLog::decode(&log.encode()).unwrap();
        assert_eq!(back.events(), log.events());
        assert_eq!(back.encode(), log.encode());
        assert!(EventLog::decode(&log.encode()[8..]).is_err());
    }
}
