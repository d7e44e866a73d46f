//! Packets of the wireless data plane: the secondary control's consensus state, and the
//! hello beacons of neighbour discovery.

/// A wireless datagram.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Packet {
    /// Secondary control: a VSC's consensus state.
    Gossip(Gossip),
    /// Neighbour discovery: "DER `from` is here".
    Hello(Hello),
}

/// `a_u(k) = [v̄_u, ī_u/α_u]`: one VSC's consensus state after secondary period `k`.
///
/// The current component is per-unit (divided by the sharing coefficient α_u), so that the
/// consensus averages a quantity that is equal at every VSC under proportional sharing
/// (see docs/model.md, eq. correction). Under the paper's printed form
/// (`[control] secondary_form = "paper"`) it carries ī_u, the estimate of the average
/// current, instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gossip {
    /// Sender's DER id.
    pub from: u32,
    /// Secondary period k in which it was sent.
    pub period: u64,
    /// v̄_u, the sender's estimate of the average VSC voltage [V].
    pub v_bar: f64,
    /// ī_u/α_u, the sender's estimate of the average per-unit VSC current [A] (ī_u, the
    /// average VSC current, in the paper's form).
    pub i_bar_pu: f64,
}

/// A discovery beacon sent during the T^d window of each tertiary period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hello {
    /// Sender's DER id.
    pub from: u32,
    /// Tertiary period of the discovery.
    pub period: u64,
}

const GOSSIP: u8 = 1;
const HELLO: u8 = 2;

impl Packet {
    /// Largest wire encoding [bytes].
    pub const MAX_WIRE_SIZE: usize = 29;

    pub fn from(&self) -> u32 {
        match self {
            Packet::Gossip(g) => g.from,
            Packet::Hello(h) => h.from,
        }
    }

    /// Little-endian wire encoding (a type byte, then the fields), for runtimes that send
    /// real datagrams. Returns the buffer and the used length.
    pub fn encode(&self) -> ([u8; Self::MAX_WIRE_SIZE], usize) {
        let mut out = [0u8; Self::MAX_WIRE_SIZE];
        match self {
            Packet::Gossip(g) => {
                out[0] = GOSSIP;
                out[1..5].copy_from_slice(&g.from.to_le_bytes());
                out[5..13].copy_from_slice(&g.period.to_le_bytes());
                out[13..21].copy_from_slice(&g.v_bar.to_le_bytes());
                out[21..29].copy_from_slice(&g.i_bar_pu.to_le_bytes());
                (out, 29)
            }
            Packet::Hello(h) => {
                out[0] = HELLO;
                out[1..5].copy_from_slice(&h.from.to_le_bytes());
                out[5..13].copy_from_slice(&h.period.to_le_bytes());
                (out, 13)
            }
        }
    }

    /// Decodes a datagram; `None` when its type or length is wrong or a value is not finite.
    pub fn decode(bytes: &[u8]) -> Option<Packet> {
        let u32_at = |at: usize| -> Option<u32> {
            Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
        };
        let u64_at = |at: usize| -> Option<u64> {
            Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
        };
        match (bytes.first()?, bytes.len()) {
            (&GOSSIP, 29) => {
                let g = Gossip {
                    from: u32_at(1)?,
                    period: u64_at(5)?,
                    v_bar: f64::from_bits(u64_at(13)?),
                    i_bar_pu: f64::from_bits(u64_at(21)?),
                };
                (g.v_bar.is_finite() && g.i_bar_pu.is_finite()).then_some(Packet::Gossip(g))
            }
            (&HELLO, 13) => Some(Packet::Hello(Hello {
                from: u32_at(1)?,
                period: u64_at(5)?,
            })),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip(p: Packet) -> Option<Packet> {
        let (buf, len) = p.encode();
        Packet::decode(&buf[..len])
    }

    #[test]
    fn round_trips() {
        let g = Packet::Gossip(Gossip {
            from: 7,
            period: 123_456,
            v_bar: 379.25,
            i_bar_pu: -12.5,
        });
        assert_eq!(round_trip(g), Some(g));
        let h = Packet::Hello(Hello { from: 3, period: 9 });
        assert_eq!(round_trip(h), Some(h));
    }

    #[test]
    fn rejects_bad_datagrams() {
        let p = Packet::Gossip(Gossip {
            from: 1,
            period: 0,
            v_bar: f64::NAN,
            i_bar_pu: 0.0,
        });
        assert_eq!(round_trip(p), None);
        assert_eq!(Packet::decode(&[GOSSIP; 28]), None);
        assert_eq!(Packet::decode(&[9; 13]), None);
        assert_eq!(Packet::decode(&[]), None);
    }
}
