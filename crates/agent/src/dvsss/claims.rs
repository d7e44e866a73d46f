//! Power-talk plausibility (docs/security.md, "Power-talk plausibility"): the checks every DER
//! applies to a decoded view before it runs the selection. They read the view and the
//! commissioning data only, so identical views still give identical decisions.
//!
//! - **Ratings**: a claim P_{u,M} above DER u's commissioned rating is *capped* at the rating
//!   (as the frame carries it: quantized like the claim). An honest DER never claims more than
//!   its rating, and the quantization is monotone, so an honest claim is never changed.
//! - **Mutual links** (resilient protocol): a link counts only when both its ends announce it.
//! - **Exclusion of flagged DERs**: a DER withdraws its link claims to the DERs it flagged
//!   (`Output::Flagged`); a DER that claims links to [`EXCLUDE_AFTER`] or more DERs that do
//!   not claim it back is no voltage-source candidate (a CSC in the selection).
//!
//! Also here, apart from the honest path: [`Lie`], a compromised firmware's claims, which only
//! the simulator's `insider` attack installs ([`crate::dvsss::Dvsss::compromise`]).

/// The checks, with the commissioning data they need (the same at every DER).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ClaimChecks {
    /// (id, rating [W]) of every commissioned DER: a claim above its DER's rating is capped
    /// at it. Empty: no capacity check. A DER without a rating here is not checked.
    pub ratings: Vec<(u32, f64)>,
    /// A link counts only when both its ends announce it (resilient protocol; the paper
    /// protocol's token rows report each link once, from its lower end).
    pub mutual_links: bool,
    /// Withdraw the link claims to flagged DERs, and take a DER disowned by
    /// [`EXCLUDE_AFTER`] or more DERs out of the candidates.
    pub exclude_flagged: bool,
}

/// How many of the DERs a DER claims as neighbours must disown it (announce no link back,
/// with their announcement accepted) before it is no voltage-source candidate: two, so that
/// one insider cannot exclude an honest DER on its own.
pub const EXCLUDE_AFTER: usize = 2;

impl ClaimChecks {
    /// Caps every claim of `roster` (id, P_{u,M} [W]) above its DER's rating at
    /// `quantize(rating)`, the rating as the frame would carry it.
    pub fn cap(&self, roster: &mut [(u32, f64)], quantize: impl Fn(f64) -> f64) {
        for (id, p) in roster.iter_mut() {
            if let Some(&(_, rating)) = self.ratings.iter().find(|(r, _)| r == id) {
                let ceiling = quantize(rating);
                if *p > ceiling {
                    *p = ceiling;
                }
            }
        }
    }

    /// The DERs that are no candidates, ascending: with [`ClaimChecks::exclude_flagged`],
    /// those claiming a link that [`EXCLUDE_AFTER`] or more other ends do not claim back.
    /// `one_sided` lists such claims as (claimant, other end).
    pub fn excluded(&self, one_sided: &[(u32, u32)]) -> Vec<u32> {
        if !self.exclude_flagged {
            return Vec::new();
        }
        let mut claimants: Vec<u32> = one_sided.iter().map(|&(a, _)| a).collect();
        claimants.sort_unstable();
        let mut out: Vec<u32> = claimants
            .chunk_by(|a, b| a == b)
            .filter(|same| same.len() >= EXCLUDE_AFTER)
            .map(|same| same[0])
            .collect();
        out.dedup();
        out
    }
}

/// A compromised DER's firmware on power talk (the simulator's `insider` attack; never set on
/// an honest DER): what it claims in place of the truth. Everything else (frames, timing,
/// CRCs) stays valid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lie {
    /// The capacity it claims [W] instead of its own P_{u,M}; `None`: the truth.
    pub capacity: Option<f64>,
    /// Links it claims that discovery did not find (ids).
    pub claim_links: Vec<u32>,
    /// Links found by discovery that it does not claim (ids).
    pub deny_links: Vec<u32>,
}

impl Lie {
    /// The capacity claimed by a DER whose true one is `honest` [W].
    pub fn capacity(&self, honest: f64) -> f64 {
        self.capacity.unwrap_or(honest)
    }

    /// The neighbours claimed by DER `me` whose discovery found `honest` (ascending).
    pub fn neighbours(&self, honest: &[u32], me: u32) -> Vec<u32> {
        let mut out: Vec<u32> = honest
            .iter()
            .chain(&self.claim_links)
            .copied()
            .filter(|&j| j != me && !self.deny_links.contains(&j))
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn claims_above_the_rating_are_capped_at_the_rating_as_carried() {
        let checks = ClaimChecks {
            ratings: vec![(1, 4000.0), (2, 3000.0)],
            ..ClaimChecks::default()
        };
        let mut roster = vec![(1, 9000.0), (2, 2990.0), (3, 50_000.0)];
        checks.cap(&mut roster, |w| (w / 10.0).round() * 10.0 + 0.5);
        // DER 3 has no rating: not checked.
        assert_eq!(roster, [(1, 4000.5), (2, 2990.0), (3, 50_000.0)]);
        let mut same = vec![(1, 4000.5)];
        checks.cap(&mut same, |w| w + 0.5);
        assert_eq!(same, [(1, 4000.5)], "a claim at the rating is kept");
        let off = ClaimChecks::default();
        let mut roster = vec![(1, 9000.0)];
        off.cap(&mut roster, |w| w);
        assert_eq!(roster, [(1, 9000.0)]);
    }

    #[test]
    fn a_der_is_excluded_only_when_two_or_more_disown_it() {
        let on = ClaimChecks {
            exclude_flagged: true,
            ..ClaimChecks::default()
        };
        let one_sided = [(1, 4), (5, 1), (1, 7), (3, 2)];
        assert_eq!(on.excluded(&one_sided), [1]);
        assert!(on.excluded(&[(3, 2)]).is_empty());
        assert!(ClaimChecks::default().excluded(&one_sided).is_empty());
    }

    #[test]
    fn a_lie_adds_and_removes_links_but_never_one_to_itself() {
        let lie = Lie {
            capacity: Some(9000.0),
            claim_links: vec![9, 3, 1],
            deny_links: vec![4],
        };
        assert_eq!(lie.neighbours(&[2, 4, 7], 1), [2, 3, 7, 9]);
        assert_eq!(lie.capacity(3000.0), 9000.0);
        assert_eq!(Lie::default().capacity(3000.0), 3000.0);
        assert_eq!(Lie::default().neighbours(&[2, 4], 1), [2, 4]);
    }
}
