//! The commissioned DERs' ids, which key the announcement slots: slot `k` belongs to the
//! `k`-th smallest id, whatever any DER decoded or sensed in the rounds.

/// A set of DER ids in `1..=255` (the ids a claim can carry), on the stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct IdSet([u64; 4]);

impl IdSet {
    /// The ids `1..=n` (`n` at most 255).
    pub fn first(n: usize) -> IdSet {
        (1..=n.min(255))
            .filter_map(|i| u8::try_from(i).ok())
            .collect()
    }

    pub fn insert(&mut self, id: u8) {
        self.0[usize::from(id / 64)] |= 1 << (id % 64);
    }

    pub fn contains(&self, id: u8) -> bool {
        self.0[usize::from(id / 64)] >> (id % 64) & 1 == 1
    }

    pub fn len(&self) -> usize {
        self.0.iter().map(|w| w.count_ones() as usize).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The slot of `id`: how many ids of the set are smaller, if it is in the set.
    pub fn rank(&self, id: u8) -> Option<usize> {
        self.contains(id)
            .then(|| self.iter().take_while(|&i| i < id).count())
    }

    /// The id of rank `k` (the `k`-th smallest), the inverse of [`IdSet::rank`].
    pub fn id(&self, k: usize) -> Option<u8> {
        self.iter().nth(k)
    }

    /// The ids, ascending.
    pub fn iter(&self) -> impl Iterator<Item = u8> + '_ {
        (0..=255u8).filter(|&i| self.contains(i))
    }
}

impl FromIterator<u8> for IdSet {
    fn from_iter<I: IntoIterator<Item = u8>>(ids: I) -> IdSet {
        let mut s = IdSet::default();
        for id in ids {
            s.insert(id);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_follow_the_ids() {
        let s: IdSet = [200, 3, 64, 7].into_iter().collect();
        assert_eq!(s.len(), 4);
        assert_eq!(s.iter().collect::<Vec<_>>(), [3, 7, 64, 200]);
        assert_eq!(
            [3, 7, 64, 200, 5].map(|i| s.rank(i)),
            [Some(0), Some(1), Some(2), Some(3), None]
        );
        assert_eq!(
            IdSet::first(9).iter().collect::<Vec<_>>(),
            (1..=9).collect::<Vec<_>>()
        );
    }
}
