//! Symbol-level reception of one frame: hard decisions plus the collision rule.
//!
//! The amplitude `â` of the frame is learned from the preamble `1 0`
//! (`â = (s_0 − s_1)/2`, offset `o = (s_0 + s_1)/2`, soft values `s_i` relative to the
//! baseline) or, for token messages, given from the sender's contention frame. With antipodal
//! symbols, `k` transmitters that collide produce levels `(n_1 − n_0)·a_eff`; they all send
//! the preamble, so `â = k·a_eff`, while every symbol on which they disagree has magnitude
//! at most `(k − 2)·a_eff`. The frame is marked collided when a symbol's magnitude is off
//! `â` by more than `band·â` (`band` = 0.5 by default): this catches every 2- and 3-way
//! collision of frames that differ in at least one bit (distinct ids always do) unless the
//! noise on a symbol exceeds `â/2`. The CRC catches what this rule misses.
//!
//! The rule also drops clean frames whose noise pushes a symbol out of the band: with `N`
//! samples per symbol that happens with probability about `2·Q(a_eff·√N/(2σ))` per symbol,
//! negligible at the paper's noise (`a_eff·√N/σ ≈ 100`).

use crate::powertalk::bits::Bits;
use crate::powertalk::frame::PREAMBLE;
use crate::powertalk::phy::{Demodulator, Detector, PhyTiming};
use crate::time::Instant;

/// The largest symbol magnitude, in units of the preamble's `â`, that a frame decided against
/// its preamble's midpoint keeps: the bus answers a step with a lag (the droop filter's
/// τ_f = 1 ms in Table II), so at short symbols the alternation `1 0` of the preamble reads
/// smaller than a run of equal symbols, which reaches about 1.6·â after two symbols of 2 ms
/// and 2.2·â after five on the case study's bus; where a few voltage sources hold a large
/// capacitance (6 on 7.8 mF) the preamble's `0` still reads high and a `0` after a run reads
/// 3.0–3.3·â below the midpoint. Colliding transmitters only ever read *smaller* than their
/// common preamble, so the lower side of the band, `(1 − band)·â`, is the collision rule; the
/// upper side drops a frame that a step of the bus (a load step) pushed far beyond any symbol:
/// a step of a few kW moves the bus by 8–12·â.
pub const MIDPOINT_CEILING: f64 = 5.0;

/// How the receiver obtains the frame amplitude `â`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Amplitude {
    /// From the frame's [`PREAMBLE`] (contention frames).
    Preamble,
    /// Known in advance [V] (token messages: learned from the sender's contention frame).
    Known(f64),
}

/// The symbol-level verdict on a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// All symbols within the amplitude band.
    Clean,
    /// Symbol `index` had soft value `soft` [V], off the band around `â`.
    Collision { index: usize, soft: f64 },
    /// The preamble was not `1 0` or its offset exceeded `band·â`.
    Preamble,
    /// `â` below the detector threshold θ: noise, not a frame.
    Weak,
}

/// A frame's symbols and the symbol-level checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reception {
    /// Hard decisions, preamble included.
    pub bits: Bits,
    /// â, the frame amplitude at this receiver [V].
    pub amplitude: f64,
    /// o, the preamble's offset from the baseline [V]; 0 for a known amplitude.
    pub offset: f64,
    /// Half the largest step between consecutive soft values [V]: below θ nothing was sent
    /// (an empty slot), whatever the checks say. Every frame starts with the step of its
    /// preamble (`2â`); a slow drift of the bus makes only small steps.
    pub swing: f64,
    pub check: Check,
}

/// Receives one frame of a known number of symbols starting at a known time.
#[derive(Clone, Copy, Debug)]
pub struct FrameRx {
    demod: Demodulator,
    symbols: usize,
    amplitude: Amplitude,
    det: Detector,
    first: f64,
    learned: f64,
    offset: f64,
    /// The previous soft value [V] and the largest step between consecutive ones.
    last: f64,
    step: f64,
    bits: Bits,
    check: Check,
    done: bool,
    start: Instant,
    end: Instant,
}

impl FrameRx {
    /// A receiver of `symbols` symbols starting at `start`.
    pub fn new(
        phy: &PhyTiming,
        det: &Detector,
        start: Instant,
        symbols: usize,
        amplitude: Amplitude,
    ) -> FrameRx {
        FrameRx {
            demod: Demodulator::new(phy, start, det.baseline),
            symbols,
            amplitude,
            det: *det,
            first: 0.0,
            learned: match amplitude {
                Amplitude::Known(a) => a,
                Amplitude::Preamble => f64::NAN,
            },
            offset: 0.0,
            last: f64::NAN,
            step: 0.0,
            bits: Bits::new(),
            check: Check::Clean,
            done: false,
            start,
            end: start + phy.symbol.times(symbols),
        }
    }

    /// Start of the first symbol.
    pub fn start(&self) -> Instant {
        self.start
    }

    /// End of the last symbol; the reception completes at the first sample from then.
    pub fn end(&self) -> Instant {
        self.end
    }

    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Feeds one sample; returns the reception when its last symbol completed.
    #[inline]
    pub fn push(&mut self, t: Instant, v: f64) -> Option<Reception> {
        if self.done {
            return None;
        }
        let s = self.demod.push(t, v)?;
        let i = s.index;
        if i > 0 {
            self.step = self.step.max((s.soft - self.last).abs());
        }
        self.last = s.soft;
        let preamble = matches!(self.amplitude, Amplitude::Preamble);
        let midpoint = preamble && self.det.midpoint;
        if preamble && i == 0 {
            self.first = s.soft;
            if !midpoint {
                self.bits.push(s.bit());
            }
        } else if preamble && i == 1 {
            self.learned = 0.5 * (self.first - s.soft);
            self.offset = 0.5 * (self.first + s.soft);
            let decided = if midpoint {
                // Relative to the midpoint the two symbols are ±â: only their order counts.
                [self.learned > 0.0, self.learned < 0.0]
            } else {
                [self.first > 0.0, s.soft > 0.0]
            };
            if midpoint {
                self.bits.push(decided[0]);
            }
            self.bits.push(if midpoint { decided[1] } else { s.bit() });
            if decided != PREAMBLE {
                self.flag(Check::Preamble);
            } else if self.learned.is_nan() || self.learned < self.det.threshold {
                self.flag(Check::Weak);
            } else if !midpoint && self.offset.abs() > self.det.band * self.learned {
                self.flag(Check::Preamble);
            }
        } else {
            let soft = if midpoint {
                s.soft - self.offset
            } else {
                s.soft
            };
            self.bits.push(soft > 0.0);
            let ceiling = if midpoint {
                MIDPOINT_CEILING
            } else {
                1.0 + self.det.band
            };
            let magnitude = soft.abs();
            if magnitude < (1.0 - self.det.band) * self.learned
                || magnitude > ceiling * self.learned
                || soft.is_nan()
            {
                self.flag(Check::Collision { index: i, soft });
            }
        }
        if self.bits.len() < self.symbols {
            return None;
        }
        self.done = true;
        Some(Reception {
            bits: self.bits,
            amplitude: self.learned,
            offset: self.offset,
            swing: 0.5 * self.step,
            check: self.check,
        })
    }

    /// Keeps the first reason to drop the frame.
    fn flag(&mut self, check: Check) {
        if self.check == Check::Clean {
            self.check = check;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::powertalk::frame::ContentionFrame;
    use crate::powertalk::phy::level;
    use crate::time::Span;

    const TPC: Span = Span::from_nanos(100_000);

    /// Feeds an ideal bus carrying the sum of `frames` (each at `a_eff`), returns the result.
    fn receive(frames: &[(Bits, f64)], offset: f64, amplitude: Amplitude) -> Reception {
        let phy = PhyTiming::PAPER;
        let det = Detector::for_amplitude(380.0, 0.1);
        let n = frames[0].0.len();
        let mut rx = FrameRx::new(&phy, &det, Instant::ZERO, n, amplitude);
        assert_eq!(rx.end(), Instant::ZERO + phy.symbol.times(n));
        for k in 0..=n * 100 {
            let sym = k / 100;
            let v = 380.0
                + offset
                + frames
                    .iter()
                    .filter_map(|(b, a)| b.get(sym).map(|bit| a * level(bit)))
                    .sum::<f64>();
            if let Some(r) = rx.push(Instant::ZERO + TPC * k as u64, v) {
                assert_eq!(k, n * 100);
                return r;
            }
        }
        panic!("no reception");
    }

    #[test]
    fn clean_frame_learns_its_amplitude() {
        let f = ContentionFrame::new(17, 2500.0).unwrap().encode();
        let r = receive(&[(f, 0.125)], 0.01, Amplitude::Preamble);
        assert_eq!(r.check, Check::Clean);
        assert_eq!(r.bits, f);
        assert!((r.amplitude - 0.125).abs() < 1e-9);
        assert!((r.offset - 0.01).abs() < 1e-9);
    }

    #[test]
    fn collisions_of_two_and_three_are_flagged() {
        let a = ContentionFrame::new(17, 2500.0).unwrap().encode();
        let b = ContentionFrame::new(18, 2500.0).unwrap().encode();
        let c = ContentionFrame::new(200, 900.0).unwrap().encode();
        let r = receive(&[(a, 0.125), (b, 0.125)], 0.0, Amplitude::Preamble);
        assert!(matches!(r.check, Check::Collision { .. }), "{r:?}");
        assert!((r.amplitude - 0.25).abs() < 1e-9);
        let r = receive(
            &[(a, 0.125), (b, 0.125), (c, 0.125)],
            0.0,
            Amplitude::Preamble,
        );
        assert!(matches!(r.check, Check::Collision { .. }), "{r:?}");
        // A much weaker collider is captured: the strong frame is received intact.
        let r = receive(&[(a, 0.125), (b, 0.01)], 0.0, Amplitude::Preamble);
        assert_eq!((r.check, r.bits), (Check::Clean, a));
    }

    #[test]
    fn bad_preambles_and_noise_are_rejected() {
        let mut f = ContentionFrame::new(3, 100.0).unwrap().encode();
        f.flip(0);
        f.flip(1);
        assert_eq!(
            receive(&[(f, 0.125)], 0.0, Amplitude::Preamble).check,
            Check::Preamble
        );
        let f = ContentionFrame::new(3, 100.0).unwrap().encode();
        assert_eq!(
            receive(&[(f, 0.125)], 0.1, Amplitude::Preamble).check,
            Check::Preamble
        );
        assert_eq!(
            receive(&[(f, 0.02)], 0.0, Amplitude::Preamble).check,
            Check::Weak
        );
    }

    #[test]
    fn known_amplitude_checks_every_symbol() {
        let m: Bits = [true, true, false, true].into_iter().collect();
        let r = receive(&[(m, 0.125)], 0.0, Amplitude::Known(0.125));
        assert_eq!((r.check, r.bits), (Check::Clean, m));
        let r = receive(&[(m, 0.125)], 0.0, Amplitude::Known(0.3));
        assert!(matches!(r.check, Check::Collision { index: 0, .. }));
    }
    /// Feeds symbols at `levels` [V] above the baseline, decided against the preamble's
    /// midpoint (the resilient channel's detector).
    fn receive_midpoint(levels: &[f64]) -> Reception {
        let phy = PhyTiming::PAPER;
        let det = Detector {
            baseline: 380.0,
            threshold: 0.02,
            band: Detector::BAND,
            midpoint: true,
        };
        let n = levels.len();
        let mut rx = FrameRx::new(&phy, &det, Instant::ZERO, n, Amplitude::Preamble);
        for k in 0..=n * 100 {
            let v = 380.0 + levels.get(k / 100).copied().unwrap_or(0.0);
            if let Some(r) = rx.push(Instant::ZERO + TPC * k as u64, v) {
                return r;
            }
        }
        panic!("no reception");
    }

    /// The answer of a bus where 6 voltage sources hold 7.8 mF to 2 ms symbols (measured in
    /// the co-simulation): the preamble's `0` still reads high (â = 0.056 V around a midpoint
    /// 0.127 V up), and a `0` after a run reads 3.0–3.3·â below the midpoint. Such frames are
    /// kept; a load step that moves the bus by 8·â is not.
    #[test]
    fn the_midpoint_band_keeps_a_slow_bus_and_drops_a_step() {
        let (one, zero, slow_zero) = (0.17, -0.04, -0.058);
        let frame = [0.183, 0.071, one, one, zero, one, zero, slow_zero];
        let r = receive_midpoint(&frame);
        assert_eq!(r.check, Check::Clean, "{r:?}");
        assert!((r.amplitude - 0.056).abs() < 1e-9 && (r.offset - 0.127).abs() < 1e-9);
        assert!((r.offset - slow_zero) / r.amplitude > 3.2);
        let bits: Bits = [true, false, true, true, false, true, false, false]
            .into_iter()
            .collect();
        assert_eq!(r.bits, bits);
        let mut stepped = frame;
        stepped[6] = 0.127 + 8.0 * 0.056;
        assert!(matches!(
            receive_midpoint(&stepped).check,
            Check::Collision { index: 6, .. }
        ));
    }
}
