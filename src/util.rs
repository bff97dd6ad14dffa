//! Small shared helpers: robust statistics and text distance.
//!
//! Takes: slices of numbers, pairs of words.
//! Gives: [`median`], [`trimmed_mean`], [`percentile`] (one rounding rule for every
//! report), [`edit_distance`] and [`edit_distance_within`] (for did-you-mean hints).
//! Must never: allocate on the per-frame path beyond what the caller hands in, or
//! panic on empty input (empty lists give 0).

/// The median of `v` (sorted in place; 0 when empty).
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The median of a list, leaving it untouched (0 when empty).
pub fn median_of(v: &[f64]) -> f64 {
    median(&mut v.to_vec())
}

/// The mean of the middle half of `v` (sorted in place; the median for fewer than 4
/// values): robust to outliers like a median, less noisy on jitter.
pub fn trimmed_mean(v: &mut [f64]) -> f64 {
    if v.len() < 4 {
        return median(v);
    }
    v.sort_by(f64::total_cmp);
    let k = v.len() / 4;
    let mid = &v[k..v.len() - k];
    mid.iter().sum::<f64>() / mid.len() as f64
}

/// The `q`-quantile (0 ≤ q ≤ 1) of an already sorted list by the nearest-rank rule
/// on `(n − 1)·q` (rounded), so that every report rounds the same way; 0 when empty.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Levenshtein distance between two words (in characters).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    edit_distance_of(&a, &b)
}

/// [`edit_distance`] when it is at most `max`, else `None`. Strings whose lengths differ
/// by more than `max` are turned down without building the distance table, so a
/// did-you-mean over a hostile (megabyte-long) word costs nothing.
pub fn edit_distance_within(a: &str, b: &str, max: usize) -> Option<usize> {
    if a.chars().count().abs_diff(b.chars().count()) > max {
        return None;
    }
    let d = edit_distance(a, b);
    (d <= max).then_some(d)
}

/// Levenshtein distance between two sequences (insertions, deletions, substitutions).
pub fn edit_distance_of<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        assert_eq!(median(&mut []), 0.0);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(
            trimmed_mean(&mut [100.0, 1.0, 2.0, 3.0, 2.0, -50.0, 2.0, 2.0]),
            2.0
        );
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&s, 0.5), 3.0);
        assert_eq!(percentile(&s, 0.9), 5.0);
        assert_eq!(percentile(&s, 0.1), 1.0);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("loop", "loop"), 0);
        assert_eq!(edit_distance("lop", "loop"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance_within("lop", "loop", 2), Some(1));
        assert_eq!(edit_distance_within("kitten", "sitting", 2), None);
        assert_eq!(edit_distance_within(&"x".repeat(100_000), "loop", 2), None);
        assert_eq!(
            edit_distance_of(&["point", "yes"], &["point", "point", "yes"]),
            1
        );
    }
}
