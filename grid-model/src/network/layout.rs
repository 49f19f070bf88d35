//! Bus positions for drawing a network: a deterministic graph layout (pivot MDS start,
//! then stress majorisation on hop distances) or coordinates read from a `bus,x,y` CSV.
//!
//! The layout uses every branch, in service or not, so pictures of different states of
//! one case share the same positions.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::case::Case;

/// Errors of the layout and of the coordinates file.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// The case has no buses.
    #[error("the case has no buses to lay out")]
    Empty,
    /// The case is too large for the all-pairs layout.
    #[error("{buses} buses: the graph layout stops at {MAX_BUSES} (give bus coordinates)")]
    TooLarge {
        /// Buses in the case.
        buses: usize,
    },
    /// A line of the coordinates file is malformed.
    #[error("coordinates line {line}: {message}")]
    Coords {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Buses of the case that the coordinates file does not place.
    #[error("the coordinates file places no position for {count} buses (first: bus {first})")]
    Missing {
        /// How many.
        count: usize,
        /// External number of the first one.
        first: u32,
    },
}

/// Positions of the buses of a case, in the case's bus order. `y` grows upward.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// `(x, y)` of each bus.
    pub pos: Vec<[f64; 2]>,
}

/// Settings of the graph layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutOptions {
    /// Seed of the start jitter and of the first pivot.
    pub seed: u64,
    /// Most stress-majorisation sweeps.
    pub max_iterations: usize,
    /// Stop when the relative decrease of the stress in one sweep is below this.
    pub tolerance: f64,
    /// Pivots of the pivot-MDS start.
    pub pivots: usize,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        LayoutOptions {
            seed: 1,
            max_iterations: 300,
            tolerance: 1e-4,
            pivots: 50,
        }
    }
}

/// Largest case [`Layout::graph`] lays out (its work and memory grow with the square of
/// the buses: 50 MB of hop distances here).
pub const MAX_BUSES: usize = 5000;

/// Unreachable pair in the hop-distance matrix.
const FAR: u16 = u16::MAX;

impl Layout {
    /// Lays out `case` by stress majorisation (Gansner, Koren and North 2004) on hop
    /// distances, started from pivot MDS (Brandes and Pich 2006) with seeded jitter. The
    /// same case and options always give the same positions; pairs in different
    /// components are kept one hop beyond the largest distance.
    pub fn graph(case: &Case, opts: &LayoutOptions) -> Result<Layout, LayoutError> {
        let n = case.buses.len();
        if n == 0 {
            return Err(LayoutError::Empty);
        }
        if n > MAX_BUSES {
            return Err(LayoutError::TooLarge { buses: n });
        }
        let adj = adjacency(case);
        let dist = hop_distances(&adj);
        let far = dist
            .iter()
            .filter(|&&d| d != FAR)
            .max()
            .copied()
            .unwrap_or(1)
            .saturating_add(1);
        let d = |i: usize, j: usize| -> f64 {
            match dist[i * n + j] {
                FAR => f64::from(far),
                h => f64::from(h),
            }
        };
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mut pos = pivot_mds(n, &d, opts.pivots, &mut rng);
        for p in &mut pos {
            p[0] += rng.gen_range(-0.05..0.05);
            p[1] += rng.gen_range(-0.05..0.05);
        }
        let mut prev = stress(&pos, &d);
        for _ in 0..opts.max_iterations {
            for i in 0..n {
                let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
                for j in (0..n).filter(|&j| j != i) {
                    let dij = d(i, j);
                    let w = 1.0 / (dij * dij);
                    let (dx, dy) = (pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]);
                    let norm = dx.hypot(dy);
                    let (ux, uy) = if norm > 1e-12 {
                        (dx / norm, dy / norm)
                    } else {
                        // Coincident: push apart along a direction fixed by the indices.
                        let a = (i * 31 + j * 17) as f64;
                        (a.cos(), a.sin())
                    };
                    sx += w * (pos[j][0] + dij * ux);
                    sy += w * (pos[j][1] + dij * uy);
                    sw += w;
                }
                if sw > 0.0 {
                    pos[i] = [sx / sw, sy / sw];
                }
            }
            let s = stress(&pos, &d);
            let done = prev - s <= opts.tolerance * prev.max(1e-12);
            prev = s;
            if done {
                break;
            }
        }
        Ok(Layout { pos })
    }

    /// Reads positions from CSV text with a `bus,x,y` header (external bus numbers; `#`
    /// lines and blank lines skipped). Every bus of `case` must be placed; rows for buses
    /// that the case does not have are ignored.
    pub fn from_csv(text: &str, case: &Case) -> Result<Layout, LayoutError> {
        let mut pos: Vec<Option<[f64; 2]>> = vec![None; case.buses.len()];
        let mut header = true;
        for (k, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let err = |message: String| LayoutError::Coords {
                line: k + 1,
                message,
            };
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if header {
                header = false;
                let names: Vec<String> = cells.iter().map(|c| c.to_ascii_lowercase()).collect();
                if names != ["bus", "x", "y"] {
                    return Err(err(format!(
                        "expected the header `bus,x,y`, found `{line}`"
                    )));
                }
                continue;
            }
            let [bus, x, y] = cells[..] else {
                return Err(err(format!("expected 3 fields, found {}", cells.len())));
            };
            let bus: u32 = bus
                .parse()
                .map_err(|_| err(format!("`{bus}` is not a bus number")))?;
            let num = |s: &str| -> Result<f64, LayoutError> {
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("`{s}` is not a finite number")))
            };
            let p = [num(x)?, num(y)?];
            if let Some(b) = case.bus_idx(bus) {
                pos[b] = Some(p);
            }
        }
        if header {
            return Err(LayoutError::Coords {
                line: 1,
                message: "empty file (expected the header `bus,x,y`)".into(),
            });
        }
        let missing: Vec<usize> = (0..pos.len()).filter(|&b| pos[b].is_none()).collect();
        if let Some(&first) = missing.first() {
            return Err(LayoutError::Missing {
                count: missing.len(),
                first: case.buses[first].number,
            });
        }
        Ok(Layout {
            pos: pos.into_iter().flatten().collect(),
        })
    }

    /// The bounding box `[x_min, y_min, x_max, y_max]`.
    pub fn bounds(&self) -> [f64; 4] {
        self.pos.iter().fold(
            [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
            |b, p| {
                [
                    b[0].min(p[0]),
                    b[1].min(p[1]),
                    b[2].max(p[0]),
                    b[3].max(p[1]),
                ]
            },
        )
    }
}

/// Neighbours of each bus over every branch (parallel branches once).
fn adjacency(case: &Case) -> Vec<Vec<usize>> {
    let n = case.buses.len();
    let mut adj = vec![Vec::new(); n];
    for br in case
        .branches
        .iter()
        .filter(|b| b.from < n && b.to < n && b.from != b.to)
    {
        adj[br.from].push(br.to);
        adj[br.to].push(br.from);
    }
    for a in &mut adj {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// All-pairs hop distances by breadth-first search, row-major.
fn hop_distances(adj: &[Vec<usize>]) -> Vec<u16> {
    let n = adj.len();
    let mut dist = vec![FAR; n * n];
    let mut queue = VecDeque::new();
    for s in 0..n {
        let row = &mut dist[s * n..(s + 1) * n];
        row[s] = 0;
        queue.push_back(s);
        while let Some(u) = queue.pop_front() {
            let du = row[u];
            for &v in &adj[u] {
                if row[v] == FAR {
                    row[v] = du.saturating_add(1).min(FAR - 1);
                    queue.push_back(v);
                }
            }
        }
    }
    dist
}

/// Pivot MDS: double-centred squared distances to `k` max-min pivots, projected on the two
/// leading eigenvectors (power iteration on the k × k Gram matrix).
fn pivot_mds(
    n: usize,
    d: &impl Fn(usize, usize) -> f64,
    k: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<[f64; 2]> {
    let k = k.clamp(1, n);
    let mut pivots = vec![rng.gen_range(0..n)];
    let mut nearest: Vec<f64> = (0..n).map(|i| d(pivots[0], i)).collect();
    while pivots.len() < k {
        let next = (0..n)
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        if nearest[next] <= 0.0 {
            break;
        }
        pivots.push(next);
        for (i, m) in nearest.iter_mut().enumerate() {
            *m = m.min(d(next, i));
        }
    }
    let k = pivots.len();
    // C[i][j] = -1/2 (d² − row mean − column mean + grand mean).
    let mut c = vec![0.0; n * k];
    for i in 0..n {
        for (j, &p) in pivots.iter().enumerate() {
            let v = d(i, p);
            c[i * k + j] = v * v;
        }
    }
    let mut col_mean = vec![0.0; k];
    for i in 0..n {
        for j in 0..k {
            col_mean[j] += c[i * k + j] / n as f64;
        }
    }
    let grand = col_mean.iter().sum::<f64>() / k as f64;
    for i in 0..n {
        let row_mean = c[i * k..(i + 1) * k].iter().sum::<f64>() / k as f64;
        for j in 0..k {
            c[i * k + j] = -0.5 * (c[i * k + j] - row_mean - col_mean[j] + grand);
        }
    }
    let mut gram = vec![0.0; k * k];
    for i in 0..n {
        let row = &c[i * k..(i + 1) * k];
        for a in 0..k {
            for b in 0..k {
                gram[a * k + b] += row[a] * row[b];
            }
        }
    }
    let mut axes: Vec<Vec<f64>> = Vec::new();
    for axis in 0..2 {
        let mut v: Vec<f64> = (0..k)
            .map(|j| 1.0 + ((j * 7 + axis * 3) % 11) as f64)
            .collect();
        for _ in 0..200 {
            let mut w: Vec<f64> = (0..k)
                .map(|a| (0..k).map(|b| gram[a * k + b] * v[b]).sum())
                .collect();
            for u in &axes {
                let dot: f64 = w.iter().zip(u).map(|(x, y)| x * y).sum();
                for (x, y) in w.iter_mut().zip(u) {
                    *x -= dot * y;
                }
            }
            let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm < 1e-12 {
                break;
            }
            v = w.into_iter().map(|x| x / norm).collect();
        }
        axes.push(v);
    }
    let raw: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let row = &c[i * k..(i + 1) * k];
            let proj = |u: &[f64]| row.iter().zip(u).map(|(x, y)| x * y).sum::<f64>();
            [finite(proj(&axes[0])), finite(proj(&axes[1]))]
        })
        .collect();
    // Least-squares scale onto the hop distances to the pivots.
    let (mut num, mut den) = (0.0, 0.0);
    for (i, p) in raw.iter().enumerate() {
        for &q in &pivots {
            let e = (p[0] - raw[q][0]).hypot(p[1] - raw[q][1]);
            num += e * d(i, q);
            den += e * e;
        }
    }
    let s = if den > 1e-12 { num / den } else { 1.0 };
    raw.into_iter().map(|[x, y]| [x * s, y * s]).collect()
}

fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// Weighted stress `Σ_{i<j} d_ij⁻² (‖x_i − x_j‖ − d_ij)²`.
fn stress(pos: &[[f64; 2]], d: &impl Fn(usize, usize) -> f64) -> f64 {
    let n = pos.len();
    let mut s = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            let dij = d(i, j);
            let e = (pos[i][0] - pos[j][0]).hypot(pos[i][1] - pos[j][1]) - dij;
            s += e * e / (dij * dij);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::io::matpower::parse_matpower;

    fn case39() -> Case {
        parse_matpower(
            include_str!("../../../cases/matpower/case39.m"),
            Path::new("case39.m"),
        )
        .expect("case39 parses")
    }

    fn min_spacing(l: &Layout) -> f64 {
        let mut m = f64::INFINITY;
        for (i, a) in l.pos.iter().enumerate() {
            for b in &l.pos[i + 1..] {
                m = m.min((a[0] - b[0]).hypot(a[1] - b[1]));
            }
        }
        m
    }

    #[test]
    fn the_layout_is_deterministic_finite_and_separates_every_bus() {
        let case = case39();
        let opts = LayoutOptions::default();
        let a = Layout::graph(&case, &opts).unwrap();
        let b = Layout::graph(&case, &opts).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.pos.len(), 39);
        assert!(a.pos.iter().flatten().all(|v| v.is_finite()));
        assert!(min_spacing(&a) > 0.2, "buses {:.3} apart", min_spacing(&a));
        let other = Layout::graph(&case, &LayoutOptions { seed: 7, ..opts }).unwrap();
        assert_ne!(a, other, "the seed changes the start");
    }

    #[test]
    fn neighbours_sit_about_one_hop_apart() {
        let case = case39();
        let l = Layout::graph(&case, &LayoutOptions::default()).unwrap();
        let lengths: Vec<f64> = case
            .branches
            .iter()
            .map(|br| {
                let (a, b) = (l.pos[br.from], l.pos[br.to]);
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .collect();
        let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
        assert!((0.6..1.6).contains(&mean), "mean branch length {mean}");
    }

    #[test]
    fn twin_leaves_and_separate_components_get_distinct_points() {
        // Buses 2 and 3 hang off bus 1 alike (identical distances); bus 4 is isolated.
        let mut case = case39();
        case.branches.truncate(0);
        case.buses.truncate(4);
        let mut br = case39().branches[0].clone();
        for (f, t) in [(0, 1), (0, 2)] {
            br.from = f;
            br.to = t;
            case.branches.push(br.clone());
        }
        let l = Layout::graph(&case, &LayoutOptions::default()).unwrap();
        assert!(l.pos.iter().flatten().all(|v| v.is_finite()));
        assert!(min_spacing(&l) > 0.2, "{:?}", l.pos);
    }

    #[test]
    fn coordinates_come_from_csv_and_every_bus_must_be_placed() {
        let case = case39();
        let mut text = String::from("# positions\nbus,x,y\n");
        for b in &case.buses {
            text.push_str(&format!("{},{},{}\n", b.number, b.number, 2 * b.number));
        }
        text.push_str("999,0,0\n");
        let l = Layout::from_csv(&text, &case).unwrap();
        assert_eq!(l.pos[4], [5.0, 10.0]);
        assert_eq!(l.bounds(), [1.0, 2.0, 39.0, 78.0]);
        let short: String = text.lines().take(10).map(|s| format!("{s}\n")).collect();
        assert!(matches!(
            Layout::from_csv(&short, &case),
            Err(LayoutError::Missing {
                count: 31,
                first: 9
            })
        ));
        for bad in [
            "x,y\n1,2\n",
            "bus,x,y\n1,2\n",
            "bus,x,y\n1,a,2\n",
            "bus,x,y\n1,inf,2\n",
            "",
        ] {
            assert!(
                matches!(
                    Layout::from_csv(bad, &case),
                    Err(LayoutError::Coords { .. })
                ),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn a_case_beyond_the_limit_is_refused_before_any_work() {
        let mut case = case39();
        let bus = case.buses[0].clone();
        case.buses = (0..=MAX_BUSES as u32)
            .map(|k| crate::Bus {
                number: k + 1,
                ..bus.clone()
            })
            .collect();
        case.branches.clear();
        assert!(matches!(
            Layout::graph(&case, &LayoutOptions::default()),
            Err(LayoutError::TooLarge { buses }) if buses == MAX_BUSES + 1
        ));
    }

    #[test]
    fn an_empty_case_is_an_error() {
        let case = Case::new("empty", 100.0);
        assert!(matches!(
            Layout::graph(&case, &LayoutOptions::default()),
            Err(LayoutError::Empty)
        ));
    }
}
