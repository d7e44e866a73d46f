//! P_{u,M} on the wire for real converters: a 12-bit logarithmic code from 1 W to 1 MW.
//!
//! The paper protocol's frames carry the capacity in 10 bits of 10 W steps (0 ..= 10 230 W,
//! [`crate::powertalk::frame::Capacity`]), too little for a 20 kW converter. The resilient
//! protocol carries it as a [`WideCapacity`]: code 0 is 0 W, code `c ≥ 1` is
//! `P_min·q^(c − 1)` with `P_min` = 1 W and `q = (1 MW / 1 W)^(1/4094)` = 1.003380, so code
//! 4095 is 1 MW. Consecutive codes differ by 0.338 %: every capacity in [1 W, 1 MW] is carried
//! within ±0.169 % ([`WIDE_RESOLUTION`]); below 0.5 W it is sent as 0 W. The error is relative,
//! so a case-study DER of 3 kW is carried within ±5 W, as good as the 10 W steps, and a
//! 500 kW converter within ±845 W. Every DER, the sender included, uses the quantized value
//! ([`WideCapacity::watts`]) so that all run the selection on the same numbers.

/// Width of the capacity field [bits].
pub const WIDE_CAPACITY_BITS: usize = 12;
/// Smallest non-zero capacity carried exactly (code 1) [W].
pub const WIDE_MIN_WATTS: f64 = 1.0;
/// Largest capacity (code 4095) [W].
pub const WIDE_MAX_WATTS: f64 = 1.0e6;
/// Largest code.
const MAX_CODE: u16 = (1 << WIDE_CAPACITY_BITS) - 1;
/// Half the ratio between consecutive codes, minus one: the worst relative quantization error
/// in [1 W, 1 MW].
pub const WIDE_RESOLUTION: f64 = 0.00169;

/// The capacity that cannot be encoded.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("capacity {0} W is not a finite number in 0 ..= 1 000 000 W")]
pub struct CapacityRange(pub f64);

/// ln q, the logarithmic step between consecutive codes.
fn log_step() -> f64 {
    (WIDE_MAX_WATTS / WIDE_MIN_WATTS).ln() / f64::from(MAX_CODE - 1)
}

/// P_{u,M} quantized on the 12-bit logarithmic scale.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct WideCapacity(u16);

impl WideCapacity {
    /// The nearest code to `watts` [W] (nearest in the logarithm); an error when not finite,
    /// negative or above 1 MW by more than half a step.
    pub fn from_watts(watts: f64) -> Result<WideCapacity, CapacityRange> {
        if !watts.is_finite() || watts < 0.0 {
            return Err(CapacityRange(watts));
        }
        if watts < 0.5 * WIDE_MIN_WATTS {
            return Ok(WideCapacity(0));
        }
        let code = ((watts / WIDE_MIN_WATTS).ln() / log_step())
            .round()
            .max(0.0)
            + 1.0;
        if code > f64::from(MAX_CODE) {
            return Err(CapacityRange(watts));
        }
        Ok(WideCapacity(code as u16))
    }

    /// The capacity of `code`, `None` beyond 12 bits.
    pub fn from_code(code: u16) -> Option<WideCapacity> {
        (code <= MAX_CODE).then_some(WideCapacity(code))
    }

    pub fn code(self) -> u16 {
        self.0
    }

    /// The quantized capacity [W].
    pub fn watts(self) -> f64 {
        match self.0 {
            0 => 0.0,
            c => WIDE_MIN_WATTS * (f64::from(c - 1) * log_step()).exp(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covers_one_watt_to_one_megawatt_within_the_stated_resolution() {
        assert_eq!(WideCapacity::from_watts(0.0).unwrap().watts(), 0.0);
        assert_eq!(WideCapacity::from_watts(0.3).unwrap().watts(), 0.0);
        assert_eq!(WideCapacity::from_watts(1.0).unwrap().code(), 1);
        let top = WideCapacity::from_watts(1.0e6).unwrap();
        assert_eq!(top.code(), MAX_CODE);
        assert!((top.watts() - 1.0e6).abs() < 1e-6);
        // A log-uniform sweep of the range, plus the case study's and a 20 kW converter.
        let mut worst: f64 = 0.0;
        for k in 0..=60_000 {
            let w = 10f64.powf(6.0 * f64::from(k) / 60_000.0);
            let q = WideCapacity::from_watts(w).unwrap();
            worst = worst.max((q.watts() - w).abs() / w);
            assert_eq!(WideCapacity::from_code(q.code()), Some(q));
        }
        assert!(worst <= WIDE_RESOLUTION, "worst relative error {worst}");
        assert!(
            worst > 0.9 * WIDE_RESOLUTION,
            "the stated resolution is tight: {worst}"
        );
        for w in [1000.0, 3000.0, 4000.0, 20_000.0] {
            let q = WideCapacity::from_watts(w).unwrap().watts();
            assert!((q - w).abs() <= WIDE_RESOLUTION * w, "{w} W → {q} W");
        }
    }

    #[test]
    fn codes_are_monotonic_and_out_of_range_is_refused() {
        let mut last = 0;
        for k in 0..2000 {
            let c = WideCapacity::from_watts(f64::from(k) * 500.0)
                .unwrap()
                .code();
            assert!(c >= last);
            last = c;
        }
        for bad in [-1.0, f64::NAN, f64::INFINITY, 1.01e6] {
            assert!(WideCapacity::from_watts(bad).is_err(), "{bad}");
        }
        assert_eq!(WideCapacity::from_code(4096), None);
    }
}
