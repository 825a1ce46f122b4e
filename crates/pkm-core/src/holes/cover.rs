//! The fewest items (layouts, new holes) that together serve a set of exercises, each exercise
//! served by one item, ties broken by the total cost: exact, by dynamic programming over the
//! subsets of the exercises.

/// Most exercises a cover is computed for (3^n subset pairs).
pub const MAX_COVER_EXERCISES: usize = 12;

/// One chosen item and the exercises (bit mask) it serves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chosen {
    /// The item's index.
    pub item: usize,
    /// The exercises it serves in the cover (bit i: exercise i).
    pub mask: u32,
    /// Σ of their costs.
    pub cost: f64,
}

/// `costs[item][e]`: the cost of exercise `e` on `item` (`None`: the item cannot serve it), for
/// `n ≤ MAX_COVER_EXERCISES` exercises. Returns the cover of every exercise some item serves,
/// with the fewest items, then the least total cost, then the lowest item indices.
pub(crate) fn fewest_cover(costs: &[Vec<Option<f64>>], n: usize) -> Vec<Chosen> {
    assert!(
        n <= MAX_COVER_EXERCISES,
        "at most {MAX_COVER_EXERCISES} exercises"
    );
    let full = 1usize << n;
    // best[T]: the best single item serving all of T, (cost, item).
    let mut best: Vec<Option<(f64, usize)>> = vec![None; full];
    for (item, c) in costs.iter().enumerate() {
        let mask = (0..n)
            .filter(|&e| c.get(e).is_some_and(|v| v.is_some()))
            .fold(0usize, |m, e| m | 1 << e);
        // Every non-empty subset of the mask.
        let mut t = mask;
        while t != 0 {
            let cost: f64 = (0..n)
                .filter(|e| t >> e & 1 == 1)
                .map(|e| c[e].unwrap_or(0.0))
                .sum();
            let better = match best[t] {
                None => true,
                Some((bc, bi)) => cost < bc || (cost == bc && item < bi),
            };
            if better {
                best[t] = Some((cost, item));
            }
            t = (t - 1) & mask;
        }
    }
    let servable = (1..full)
        .filter(|&t| t.count_ones() == 1 && best[t].is_some())
        .fold(0usize, |m, t| m | t);
    // dp[S]: (items, cost, last subset) of the best cover of S.
    let mut dp: Vec<Option<(usize, f64, usize)>> = vec![None; full];
    dp[0] = Some((0, 0.0, 0));
    for s in 1..full {
        if s & !servable != 0 {
            continue;
        }
        let low = s & s.wrapping_neg();
        let rest_of = s ^ low;
        // Subsets T of S that contain S's lowest exercise.
        let mut r = rest_of;
        loop {
            let t = r | low;
            if let (Some((bc, _)), Some((k, c, _))) = (best[t], dp[s ^ t]) {
                let cand = (k + 1, c + bc, t);
                let better = match dp[s] {
                    None => true,
                    Some((bk, bcost, _)) => cand.0 < bk || (cand.0 == bk && cand.1 < bcost),
                };
                if better {
                    dp[s] = Some(cand);
                }
            }
            if r == 0 {
                break;
            }
            r = (r - 1) & rest_of;
        }
    }
    let mut out = Vec::new();
    let mut s = servable;
    while s != 0 {
        let Some((_, _, t)) = dp[s] else { break };
        if let Some((cost, item)) = best[t] {
            out.push(Chosen {
                item,
                mask: t as u32,
                cost,
            });
        }
        s ^= t;
    }
    out.sort_by_key(|c| c.mask.trailing_zeros());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every choice of k items and assignment, for tiny cases.
    fn brute(costs: &[Vec<Option<f64>>], n: usize) -> (usize, f64) {
        let items = costs.len();
        let mut best = (usize::MAX, f64::INFINITY);
        // Assign each exercise to an item (or none when no item serves it).
        let servable: Vec<usize> = (0..n)
            .filter(|&e| costs.iter().any(|c| c[e].is_some()))
            .collect();
        let mut assign = vec![0usize; servable.len()];
        loop {
            if servable
                .iter()
                .zip(&assign)
                .all(|(&e, &i)| costs[i][e].is_some())
            {
                let mut used: Vec<usize> = assign.clone();
                used.sort();
                used.dedup();
                let cost: f64 = servable
                    .iter()
                    .zip(&assign)
                    .map(|(&e, &i)| costs[i][e].unwrap())
                    .sum();
                let cand = (used.len(), cost);
                if cand.0 < best.0 || (cand.0 == best.0 && cand.1 < best.1) {
                    best = cand;
                }
            }
            let mut k = 0;
            loop {
                if k == assign.len() {
                    return best;
                }
                assign[k] += 1;
                if assign[k] < items {
                    break;
                }
                assign[k] = 0;
                k += 1;
            }
        }
    }

    #[test]
    fn the_cover_equals_brute_force() {
        // A small deterministic generator.
        let mut state = 12345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        for _ in 0..200 {
            let n = 1 + (next() * 4.0) as usize;
            let items = 1 + (next() * 5.0) as usize;
            let costs: Vec<Vec<Option<f64>>> = (0..items)
                .map(|_| {
                    (0..n)
                        .map(|_| (next() < 0.5).then(|| (next() * 10.0).round()))
                        .collect()
                })
                .collect();
            let cover = fewest_cover(&costs, n);
            let (k, cost) = brute(&costs, n);
            assert_eq!(cover.len(), k, "{costs:?}");
            let total: f64 = cover.iter().map(|c| c.cost).sum();
            assert!((total - cost).abs() < 1e-9, "{costs:?}");
            let covered = cover.iter().fold(0u32, |m, c| m | c.mask);
            for e in 0..n {
                let servable = costs.iter().any(|c| c[e].is_some());
                assert_eq!(covered >> e & 1 == 1, servable);
            }
        }
    }
}
