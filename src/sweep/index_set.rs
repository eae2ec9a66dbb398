//! A set of global run indices stored as disjoint intervals: the done and failed runs of a
//! scan. Its memory grows with the number of gaps between committed runs, never with the size
//! of the grid (a plan of 10¹² runs with one committed batch holds one interval).
//!
//! Owns: [`IndexSet`] (insert, membership, count in a range, members).

use std::collections::BTreeMap;

/// Global run indices as maximal intervals `[start, end)`: start → end, disjoint and never
/// adjacent (an insert merges neighbours).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct IndexSet(BTreeMap<u64, u64>);

impl IndexSet {
    /// The empty set for a plan of `total` runs (the bound is not stored: nothing is
    /// reserved per index).
    pub fn new(total: u64) -> Self {
        let _ = total;
        Self::default()
    }

    /// The interval holding `i`, if any.
    fn around(&self, i: u64) -> Option<(u64, u64)> {
        self.0
            .range(..=i)
            .next_back()
            .map(|(&a, &b)| (a, b))
            .filter(|&(_, b)| b > i)
    }

    /// Insert `i`; returns whether it was new.
    pub fn insert(&mut self, i: u64) -> bool {
        if self.around(i).is_some() {
            return false;
        }
        let mut start = i;
        let mut end = i + 1;
        if let Some((&a, &b)) = self.0.range(..i).next_back()
            && b == i
        {
            start = a;
        }
        if let Some(b) = self.0.remove(&end) {
            end = b;
        }
        self.0.insert(start, end);
        true
    }

    /// Membership.
    pub fn contains(&self, i: u64) -> bool {
        self.around(i).is_some()
    }

    /// Members in [a, b).
    pub fn count_range(&self, a: u64, b: u64) -> u64 {
        if a >= b {
            return 0;
        }
        let first = self.0.range(..=a).next_back();
        let rest = self.0.range(a.saturating_add(1)..b);
        first
            .into_iter()
            .chain(rest)
            .map(|(&s, &e)| e.min(b).saturating_sub(s.max(a)))
            .sum()
    }

    /// Number of members.
    pub fn len(&self) -> u64 {
        self.0.iter().map(|(a, b)| b - a).sum()
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Members, ascending (for tests and small sets).
    pub fn to_vec(&self) -> Vec<u64> {
        self.0.iter().flat_map(|(&a, &b)| a..b).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_merge_and_count_like_a_bit_set() {
        // Against a plain bit set on a pseudo-random insertion order.
        let n = 500u64;
        let mut set = IndexSet::new(n);
        let mut bits = vec![false; n as usize];
        let mut x = 12345u64;
        for _ in 0..700 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let i = (x >> 33) % n;
            assert_eq!(set.insert(i), !bits[i as usize]);
            bits[i as usize] = true;
        }
        for i in 0..n {
            assert_eq!(set.contains(i), bits[i as usize], "{i}");
        }
        for (a, b) in [
            (0, n),
            (3, 4),
            (17, 230),
            (250, 250),
            (499, 600),
            (600, 700),
        ] {
            let want = (a..b.min(n)).filter(|&i| bits[i as usize]).count() as u64;
            assert_eq!(set.count_range(a, b), want, "[{a}, {b})");
        }
        let members: Vec<u64> = (0..n).filter(|&i| bits[i as usize]).collect();
        assert_eq!(set.to_vec(), members);
        assert_eq!(set.len(), members.len() as u64);
        // Maximal intervals: no two adjacent.
        let iv: Vec<(u64, u64)> = set.0.iter().map(|(&a, &b)| (a, b)).collect();
        assert!(iv.windows(2).all(|w| w[0].1 < w[1].0), "{iv:?}");
    }

    #[test]
    fn a_huge_plan_costs_one_interval_per_committed_block() {
        let total = 1_000_000_000_000u64;
        let mut set = IndexSet::new(total);
        for i in (total - 64)..total {
            set.insert(i);
        }
        assert_eq!(set.0.len(), 1);
        assert_eq!(set.count_range(0, total), 64);
        assert!(!set.contains(0) && set.contains(total - 1));
    }
}
