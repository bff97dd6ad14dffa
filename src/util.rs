//! Small shared helpers: robust statistics and text distance.
//!
//! Takes: slices of numbers, pairs of words.
//! Gives: [`median`], [`trimmed_mean`], [`percentile`] (one rounding rule for every
//! report), [`wilson_interval`] and [`mean_of_proportions_interval`] (how far a measured
//! share can be trusted), [`edit_distance`] and [`edit_distance_within`] (for did-you-mean
//! hints).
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

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval of a share of `k` in `n` at normal quantile `z` (e.g. [`Z95`]):
/// `(low, high)` within 0..1, sensible at 0 and `n` successes and for small `n` (unlike
/// p ± z·√(p(1−p)/n)); `(0, 1)` when `n` is 0. Assumes independent trials.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (n, p) = (n as f64, k.min(n) as f64 / n as f64);
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At p = 0 and p = 1 the bound is exactly 0 or 1 (rounding would leave 1 − ε).
    let lo = if p == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if p == 1.0 {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// Interval of the unweighted mean of several shares `(k, n)` (a macro accuracy) at
/// normal quantile `z`: the mean ± z times its standard error, each share's variance
/// taken with the Agresti–Coull adjustment (k + z²/2 of n + z²), so that shares of 0 or 1
/// still carry their sampling uncertainty; clamped to 0..1. Groups with n = 0 are left
/// out; `(0, 1)` when none is left. Assumes independent trials.
pub fn mean_of_proportions_interval(groups: &[(u64, u64)], z: f64) -> (f64, f64) {
    let used = || {
        groups
            .iter()
            .filter(|g| g.1 > 0)
            .map(|&(k, n)| (k.min(n) as f64, n as f64))
    };
    let m = used().count() as f64;
    if m == 0.0 {
        return (0.0, 1.0);
    }
    let mean = used().map(|(k, n)| k / n).sum::<f64>() / m;
    let z2 = z * z;
    let var: f64 = used()
        .map(|(k, n)| {
            let pt = (k + z2 / 2.0) / (n + z2);
            pt * (1.0 - pt) / (n + z2)
        })
        .sum::<f64>()
        / (m * m);
    let half = z * var.sqrt();
    ((mean - half).max(0.0), (mean + half).min(1.0))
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
    fn intervals_of_shares() {
        // 5 of 128 (HaGRID's out-of-vocabulary hands called a pose): Wilson 1.7–8.8 %.
        let (lo, hi) = wilson_interval(5, 128, Z95);
        assert!(
            (lo - 0.0168).abs() < 5e-4 && (hi - 0.0882).abs() < 5e-4,
            "{lo} {hi}"
        );
        // None and all of ten: the textbook 0–27.8 % and 72.2–100 %.
        let (lo, hi) = wilson_interval(0, 10, Z95);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-4, "{lo} {hi}");
        let (lo, hi) = wilson_interval(10, 10, Z95);
        assert!((lo - 0.7225).abs() < 5e-4 && hi == 1.0, "{lo} {hi}");
        assert_eq!(wilson_interval(0, 0, Z95), (0.0, 1.0));
        // Ten times the hands, a narrower interval around the same share.
        let w = |k, n| {
            let (a, b) = wilson_interval(k, n, Z95);
            b - a
        };
        assert!(w(50, 1280) < 0.4 * w(5, 128));
        // The macro mean of two perfect labels of ten is still uncertain below 1.
        let (lo, hi) = mean_of_proportions_interval(&[(10, 10), (10, 10)], Z95);
        assert!(hi == 1.0 && lo > 0.85 && lo < 0.9, "{lo} {hi}");
        // It contains the mean, ignores empty groups and narrows with more hands.
        let (lo, hi) = mean_of_proportions_interval(&[(9, 10), (0, 0), (6, 10)], Z95);
        assert!(lo < 0.75 && 0.75 < hi, "{lo} {hi}");
        let (lo2, hi2) = mean_of_proportions_interval(&[(90, 100), (60, 100)], Z95);
        assert!(lo2 > lo && hi2 < hi && lo2 < 0.75 && 0.75 < hi2);
        assert_eq!(mean_of_proportions_interval(&[(0, 0)], Z95), (0.0, 1.0));
    }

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
