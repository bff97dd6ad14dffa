//! Flat-palm group selection (Mikula, Sucker & Henrich, "Gesture-based Robot Programming Enabling Non-Sequential Control Flow", eq. 3): K-means over the objects' table positions.
//!
//! Takes: the table positions of the scene's objects and a palm point.
//! Gives: the clustering ([`Clustering`]: the number of groups chosen from the
//! data, each group's members and centre) and the group nearest the palm
//! point if it lies within the acceptance radius ([`select`]).
//! Must never: depend on the order of the objects for the partition (K-means
//! is seeded, so the result is the same on every run), or return an empty group.
//!
//! How the number of groups k is chosen (see `docs/semantics.md`):
//! - one group if there is one object, or if every object lies within
//!   [`ONE_GROUP_SPREAD`] of the objects' mean position (a palm covers them all);
//! - two groups if there are two objects (farther apart than that);
//! - otherwise, for k = 2 ..= min(n − 1, 8), K-means (linfa, seeded, 3 runs of k-means++)
//!   and the mean silhouette of the partition; the k with the highest
//!   silhouette wins if it reaches [`MIN_SILHOUETTE`], else one group.
//!   Scenes under [`PARALLEL_FROM`] objects are clustered on one worker thread
//!   (rayon's fan-out costs more than the work there).

use linfa::traits::{Fit, Predict};
use linfa::DatasetBase;
use linfa_clustering::KMeans;
use ndarray_linfa::Array2;
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256Plus;
use std::sync::OnceLock;

/// Objects all within this distance (metres) of their mean form one group.
pub const ONE_GROUP_SPREAD: f64 = 0.10;
/// The smallest mean silhouette accepted for a split into several groups.
pub const MIN_SILHOUETTE: f64 = 0.5;
/// Two groups' centres must be at least this far apart (metres).
pub const MIN_SEPARATION: f64 = 0.10;
/// The largest number of groups tried.
pub const MAX_GROUPS: usize = 8;
/// The K-means seed (fixed: the same scene always gives the same groups).
pub const SEED: u64 = 42;
/// Above this many objects the mean silhouette is estimated from this many
/// objects spread evenly over the scene's order (each still measured against
/// every object): O(SILHOUETTE_SAMPLE · n), not O(n²).
pub const SILHOUETTE_SAMPLE: usize = 500;

/// The objects' partition into groups.
#[derive(Clone, Debug, PartialEq)]
pub struct Clustering {
    /// For each group: the indices (into the input points) of its members.
    pub groups: Vec<Vec<usize>>,
    /// For each group: the mean of its members' positions.
    pub centres: Vec<[f64; 2]>,
    /// The mean silhouette of the chosen partition (None for one group).
    pub silhouette: Option<f64>,
}

impl Clustering {
    /// The largest distance of a member from its group's centre.
    pub fn spread(&self, g: usize, points: &[[f64; 2]]) -> f64 {
        self.groups[g]
            .iter()
            .map(|&i| dist(points[i], self.centres[g]))
            .fold(0.0, f64::max)
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn mean(points: &[[f64; 2]], idx: &[usize]) -> [f64; 2] {
    let n = idx.len().max(1) as f64;
    let (sx, sy) = idx.iter().fold((0.0, 0.0), |(x, y), &i| {
        (x + points[i][0], y + points[i][1])
    });
    [sx / n, sy / n]
}

fn one_group(points: &[[f64; 2]]) -> Clustering {
    let all: Vec<usize> = (0..points.len()).collect();
    Clustering {
        centres: vec![mean(points, &all)],
        groups: vec![all],
        silhouette: None,
    }
}

/// From labels to groups (empty clusters dropped) and their centres.
fn from_labels(points: &[[f64; 2]], labels: &[usize], k: usize) -> Clustering {
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); k];
    for (i, &l) in labels.iter().enumerate() {
        if let Some(g) = groups.get_mut(l) {
            g.push(i);
        }
    }
    groups.retain(|g| !g.is_empty());
    let centres = groups.iter().map(|g| mean(points, g)).collect();
    Clustering {
        groups,
        centres,
        silhouette: None,
    }
}

/// The mean silhouette of a partition (a singleton's silhouette is 0): exact
/// up to [`SILHOUETTE_SAMPLE`] objects, else the mean over that many of them.
pub fn silhouette(points: &[[f64; 2]], groups: &[Vec<usize>]) -> f64 {
    if groups.len() < 2 || points.is_empty() {
        return 0.0;
    }
    let mut label = vec![0usize; points.len()];
    for (g, members) in groups.iter().enumerate() {
        for &i in members {
            label[i] = g;
        }
    }
    let n = points.len();
    let sample: Vec<usize> = if n <= SILHOUETTE_SAMPLE {
        (0..n).collect()
    } else {
        (0..SILHOUETTE_SAMPLE)
            .map(|k| k * n / SILHOUETTE_SAMPLE)
            .collect()
    };
    let mut total = 0.0;
    for &i in &sample {
        let own = &groups[label[i]];
        if own.len() < 2 {
            continue;
        }
        let a = own
            .iter()
            .filter(|&&j| j != i)
            .map(|&j| dist(points[i], points[j]))
            .sum::<f64>()
            / (own.len() - 1) as f64;
        let b = groups
            .iter()
            .enumerate()
            .filter(|(g, m)| *g != label[i] && !m.is_empty())
            .map(|(_, m)| {
                m.iter().map(|&j| dist(points[i], points[j])).sum::<f64>() / m.len() as f64
            })
            .fold(f64::INFINITY, f64::min);
        let s = if a.max(b) > 0.0 {
            (b - a) / a.max(b)
        } else {
            0.0
        };
        total += s;
    }
    total / sample.len() as f64
}

fn kmeans(points: &[[f64; 2]], k: usize) -> Option<Clustering> {
    // k-means++ draws from ranges of squared distances: far-away (finite) points
    // would overflow them, so such inputs are centred and scaled first (the
    // labels do not change; scenes of ordinary size are clustered as they are).
    if points.iter().flatten().any(|x| !x.is_finite()) {
        return None;
    }
    let scale = points.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let (shift, scale) = if scale > 1e6 {
        // The box's middle and half-side, computed without overflowing.
        let lo = |c: usize| points.iter().fold(f64::INFINITY, |a, p| a.min(p[c]));
        let hi = |c: usize| points.iter().fold(f64::NEG_INFINITY, |a, p| a.max(p[c]));
        let m = [lo(0) / 2.0 + hi(0) / 2.0, lo(1) / 2.0 + hi(1) / 2.0];
        let s = (hi(0) / 2.0 - lo(0) / 2.0).max(hi(1) / 2.0 - lo(1) / 2.0);
        (m, if s > 0.0 { s } else { 1.0 })
    } else {
        ([0.0, 0.0], 1.0)
    };
    let flat: Vec<f64> = points
        .iter()
        .flat_map(|p| [(p[0] - shift[0]) / scale, (p[1] - shift[1]) / scale])
        .collect();
    let data = Array2::from_shape_vec((points.len(), 2), flat).ok()?;
    let rng = Xoshiro256Plus::seed_from_u64(SEED);
    let model = KMeans::params_with_rng(k, rng)
        .n_runs(3)
        .tolerance(1e-6)
        .max_n_iterations(300)
        .fit(&DatasetBase::from(data.clone()))
        .ok()?;
    let labels = model.predict(&data);
    Some(from_labels(points, labels.as_slice()?, k))
}

/// Below this many points the K-means fits run on one worker thread: linfa
/// fans each iteration's tiny work out over rayon's pool, and for a study
/// scene the wake-ups cost more than the work (a live `resolved` check took
/// 6–9 ms, nearly all of it thread synchronisation). Large scenes keep the
/// whole pool.
pub const PARALLEL_FROM: usize = 2048;

fn serial_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "gesturec-kmeans".into())
            .build()
            .ok()
    })
    .as_ref()
}

/// Partitions the table positions into groups, choosing the number of groups
/// from the data (see the module documentation).
pub fn cluster(points: &[[f64; 2]]) -> Clustering {
    match serial_pool() {
        Some(pool) if points.len() < PARALLEL_FROM => pool.install(|| cluster_on(points)),
        _ => cluster_on(points),
    }
}

fn cluster_on(points: &[[f64; 2]]) -> Clustering {
    let n = points.len();
    if n == 0 {
        return Clustering {
            groups: vec![],
            centres: vec![],
            silhouette: None,
        };
    }
    if n == 1 {
        return one_group(points);
    }
    let all: Vec<usize> = (0..n).collect();
    let m = mean(points, &all);
    if points.iter().all(|p| dist(*p, m) <= ONE_GROUP_SPREAD) {
        return one_group(points);
    }
    if n == 2 {
        return Clustering {
            groups: vec![vec![0], vec![1]],
            centres: vec![points[0], points[1]],
            silhouette: None,
        };
    }
    let mut best: Option<Clustering> = None;
    for k in 2..=MAX_GROUPS.min(n - 1) {
        let Some(mut c) = kmeans(points, k) else {
            continue;
        };
        let close = c.centres.iter().enumerate().any(|(i, a)| {
            c.centres[i + 1..]
                .iter()
                .any(|b| dist(*a, *b) < MIN_SEPARATION)
        });
        if close {
            continue;
        }
        let s = silhouette(points, &c.groups);
        c.silhouette = Some(s);
        if best
            .as_ref()
            .and_then(|b| b.silhouette)
            .is_none_or(|bs| s > bs + 1e-12)
        {
            best = Some(c);
        }
    }
    match best {
        Some(b) if b.silhouette.unwrap_or(0.0) >= MIN_SILHOUETTE => b,
        _ => one_group(points),
    }
}

/// The outcome of selecting a group with a palm point.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    /// The group index, its centre's distance from the palm point.
    Group { index: usize, distance: f64 },
    /// No group close enough: the nearest one, its distance, the radius it had to be within.
    TooFar {
        nearest: usize,
        distance: f64,
        radius: f64,
    },
    /// The scene has no objects.
    Empty,
}

/// The acceptance radius of group `g`: `max(radius, spread + 0.05 m)`.
pub fn acceptance(c: &Clustering, g: usize, points: &[[f64; 2]], radius: f64) -> f64 {
    radius.max(c.spread(g, points) + 0.05)
}

/// The group whose centre is nearest the palm point, if the point lies within
/// its acceptance radius (`radius`, widened to the group's spread + 5 cm).
pub fn select(c: &Clustering, points: &[[f64; 2]], palm: [f64; 2], radius: f64) -> Selection {
    let nearest = c
        .centres
        .iter()
        .enumerate()
        .map(|(i, ctr)| (i, dist(*ctr, palm)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match nearest {
        None => Selection::Empty,
        Some((i, d)) if c.groups[i].is_empty() => Selection::TooFar {
            nearest: i,
            distance: d,
            radius,
        },
        Some((i, d)) => {
            let r = acceptance(c, i, points, radius);
            if d <= r {
                Selection::Group {
                    index: i,
                    distance: d,
                }
            } else {
                Selection::TooFar {
                    nearest: i,
                    distance: d,
                    radius: r,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(cx: f64, cy: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 2.1;
                [cx + 0.03 * a.cos(), cy + 0.03 * a.sin()]
            })
            .collect()
    }

    fn sizes(c: &Clustering) -> Vec<usize> {
        let mut s: Vec<usize> = c.groups.iter().map(Vec::len).collect();
        s.sort();
        s
    }

    #[test]
    fn finds_one_to_four_clear_groups() {
        let centres = [[0.4, 0.1], [0.3, -0.35], [0.6, 0.3], [0.1, 0.5]];
        for k in 1..=4 {
            let mut pts = Vec::new();
            for (j, c) in centres.iter().take(k).enumerate() {
                pts.extend(blob(c[0], c[1], 3 + j));
            }
            let c = cluster(&pts);
            assert_eq!(c.groups.len(), k, "k = {k}: {c:?}");
            let mut expect: Vec<usize> = (0..k).map(|j| 3 + j).collect();
            expect.sort();
            assert_eq!(sizes(&c), expect);
        }
    }

    #[test]
    fn palm_selects_the_nearest_group_or_says_how_far() {
        let mut pts = blob(0.4, 0.1, 3);
        pts.extend(blob(0.3, -0.35, 2));
        let c = cluster(&pts);
        match select(&c, &pts, [0.42, 0.1], 0.15) {
            Selection::Group { index, .. } => assert_eq!(c.groups[index].len(), 3),
            other => panic!("{other:?}"),
        }
        match select(&c, &pts, [1.5, 1.5], 0.15) {
            Selection::TooFar { distance, .. } => assert!(distance > 1.0),
            other => panic!("{other:?}"),
        }
        assert_eq!(
            select(&cluster(&[]), &[], [0.0, 0.0], 0.15),
            Selection::Empty
        );
    }

    #[test]
    fn piles_and_duplicates_do_not_break_k_means() {
        // a pile of 4 at one spot and 2 objects at another: two groups
        let pts = vec![[0.3, 0.3]; 4]
            .into_iter()
            .chain(vec![[0.6, -0.2]; 2])
            .collect::<Vec<_>>();
        let c = cluster(&pts);
        assert_eq!(sizes(&c), vec![2, 4]);
        // everything at one spot: one group
        assert_eq!(cluster(&[[0.3, 0.3]; 5]).groups.len(), 1);
    }

    #[test]
    fn large_scenes_use_a_sampled_silhouette_and_find_the_same_groups() {
        // three clear groups of 1000 objects each
        let mut pts = Vec::new();
        for c in [[0.4, 0.1], [0.1, 0.5], [0.5, -0.4]] {
            pts.extend((0..1000).map(|i| {
                let a = i as f64 * 0.61803;
                let r = 0.04 * ((i % 97) as f64 / 97.0);
                [
                    c[0] + r * (a * std::f64::consts::TAU).cos(),
                    c[1] + r * (a * std::f64::consts::TAU).sin(),
                ]
            }));
        }
        let c = cluster(&pts);
        assert_eq!(sizes(&c), vec![1000, 1000, 1000]);
        assert!(c.silhouette.unwrap() > 0.8, "{c:?}");
    }

    #[test]
    fn same_result_every_run() {
        let mut pts = blob(0.4, 0.1, 4);
        pts.extend(blob(0.1, 0.4, 4));
        pts.extend(blob(0.5, -0.3, 4));
        assert_eq!(cluster(&pts), cluster(&pts));
    }
}
