//! The secondary-control packet broadcast over the wireless data plane.

/// `a_u(k) = [v̄_u, ī_u/α_u]`: one VSC's consensus state after secondary period `k`.
///
/// The current component is per-unit (divided by the sharing coefficient α_u), so that the
/// consensus averages a quantity that is equal at every VSC under proportional sharing
/// (see docs/model.md, eq. correction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Packet {
    /// Sender's DER id.
    pub from: u32,
    /// Secondary period k in which it was sent.
    pub period: u64,
    /// v̄_u, the sender's estimate of the average VSC voltage [V].
    pub v_bar: f64,
    /// ī_u/α_u, the sender's estimate of the average per-unit VSC current [A].
    pub i_bar_pu: f64,
}

impl Packet {
    /// Size of the wire encoding [bytes].
    pub const WIRE_SIZE: usize = 28;

    /// Little-endian wire encoding, for runtimes that send real datagrams.
    pub fn encode(&self) -> [u8; Self::WIRE_SIZE] {
        let mut out = [0u8; Self::WIRE_SIZE];
        out[0..4].copy_from_slice(&self.from.to_le_bytes());
        out[4..12].copy_from_slice(&self.period.to_le_bytes());
        out[12..20].copy_from_slice(&self.v_bar.to_le_bytes());
        out[20..28].copy_from_slice(&self.i_bar_pu.to_le_bytes());
        out
    }

    /// Decodes a datagram; `None` when its length is wrong or a value is not finite.
    pub fn decode(bytes: &[u8]) -> Option<Packet> {
        let bytes: &[u8; Self::WIRE_SIZE] = bytes.try_into().ok()?;
        let word = |at: usize| -> [u8; 8] { bytes[at..at + 8].try_into().expect("8 bytes") };
        let p = Packet {
            from: u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
            period: u64::from_le_bytes(word(4)),
            v_bar: f64::from_le_bytes(word(12)),
            i_bar_pu: f64::from_le_bytes(word(20)),
        };
        (p.v_bar.is_finite() && p.i_bar_pu.is_finite()).then_some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let p = Packet {
            from: 7,
            period: 123_456,
            v_bar: 379.25,
            i_bar_pu: -12.5,
        };
        assert_eq!(Packet::decode(&p.encode()), Some(p));
    }

    #[test]
    fn rejects_bad_datagrams() {
        let p = Packet {
            from: 1,
            period: 0,
            v_bar: f64::NAN,
            i_bar_pu: 0.0,
        };
        assert_eq!(Packet::decode(&p.encode()), None);
        assert_eq!(Packet::decode(&[0u8; 27]), None);
    }
}
