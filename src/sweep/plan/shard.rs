//! Shards: the contiguous split [i·T/n, (i+1)·T/n) of the global index range and its
//! inverse.

use super::Plan;

/// Largest shard count of a plan's split (`plan --shards`, `[output] shards`, the `slurm` and
/// `k8s` arrays): `plan` lists every shard, so its report grows with the count. 10^5 is the
/// array size Kubernetes accepts for an Indexed Job and above Slurm's default `MaxArraySize`.
pub const MAX_SHARDS: u64 = 100_000;

/// Check a shard count `n` for a plan of `total` runs: 1 ≤ n ≤ min(total, [`MAX_SHARDS`])
/// (no empty shard; an empty plan has one, empty, shard). The error is the rule.
pub fn check_shard_count(n: u64, total: u64) -> Result<(), String> {
    let hi = total.clamp(1, MAX_SHARDS);
    if (1..=hi).contains(&n) {
        return Ok(());
    }
    Err(if n > MAX_SHARDS && total >= MAX_SHARDS {
        format!("the shard count {n} is above the limit of {MAX_SHARDS} shards")
    } else {
        format!(
            "the shard count {n} must lie in 1..={hi} (the sweep has {total} runs; a shard holds at least one)"
        )
    })
}

impl Plan {
    /// Global index range [start, end) of shard `i` of `n`: [i·T/n, (i+1)·T/n); for a chained
    /// plan the same split of the chains (whole chains, L runs each: [L·⌊i·C/n⌋, L·⌊(i+1)·C/n⌋)).
    pub fn shard_range(&self, i: u64, n: u64) -> std::ops::Range<u64> {
        match self.chain() {
            None => shard_range(self.total, i, n),
            Some(c) => {
                let r = shard_range(self.chains(), i, n);
                r.start * c.len()..r.end * c.len()
            }
        }
    }
}

/// Global index range of shard `i` of `n` over `total` runs.
pub fn shard_range(total: u64, i: u64, n: u64) -> std::ops::Range<u64> {
    let t = u128::from(total);
    let a = (u128::from(i) * t / u128::from(n)) as u64;
    let b = (u128::from(i + 1) * t / u128::from(n)) as u64;
    a..b
}

/// The shard owning global index `g` for `n` shards.
pub fn shard_of(total: u64, g: u64, n: u64) -> u64 {
    // Smallest i with (i+1)·T/n > g.
    let mut i = (u128::from(g) * u128::from(n) / u128::from(total.max(1))) as u64;
    while i > 0 && shard_range(total, i, n).start > g {
        i -= 1;
    }
    while shard_range(total, i, n).end <= g {
        i += 1;
    }
    i
}
