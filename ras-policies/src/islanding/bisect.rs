//! Bisection of one connected part: electrical-distance region growing from two far-apart
//! generator seeds, then Fiduccia–Mattheyses refinement of the cut flow under balance,
//! connectivity, machine and size constraints.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::network::Network;
use super::IslandingOptions;

const OUT: u8 = 2;
/// Penalty weight of an imbalance or size violation, relative to 1 MW of cut flow.
const PENALTY: f64 = 10.0;
const MAX_PASSES: usize = 8;
/// Non-improving moves tolerated in one FM pass before it stops.
const PATIENCE: usize = 40;

/// A two-way split of a part.
#[derive(Debug, Clone)]
struct Split {
    side: Vec<u8>,
    count: [usize; 2],
    machines: [u32; 2],
    inj: [f64; 2],
    load: [f64; 2],
    cut: f64,
}

/// Limits of a split, from the parent part.
#[derive(Debug, Clone, Copy)]
struct Limits {
    /// Allowed |imbalance| per MW of a side's own load (or generation, if larger).
    frac: f64,
    /// Allowance from the parent's own imbalance, MW (half to each side).
    shared_mw: f64,
    min_count: usize,
    mw_per_bus: f64,
}

impl Limits {
    fn cost(&self, cut: f64, inj: [f64; 2], load: [f64; 2], count: [usize; 2]) -> f64 {
        // A side's size is the larger of its load and its generation (≈ load + surplus).
        let over =
            |x: f64, l: f64| (x.abs() - self.frac * (l + x.max(0.0)) - self.shared_mw).max(0.0);
        let short = |c: usize| self.min_count.saturating_sub(c) as f64 * self.mw_per_bus;
        let penalty =
            over(inj[0], load[0]) + over(inj[1], load[1]) + short(count[0]) + short(count[1]);
        cut + PENALTY * penalty
    }
}

/// Min-heap entry for Dijkstra.
#[derive(PartialEq)]
struct Entry(f64, usize);
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Workspace of the bisection of one part.
pub(crate) struct Bisector<'a> {
    net: &'a Network,
    /// |flow| per branch, MW.
    flow: &'a [f64],
    opts: &'a IslandingOptions,
    part: Vec<usize>,
    in_part: Vec<bool>,
    dist: Vec<f64>,
    label: Vec<u8>,
    heap: BinaryHeap<Entry>,
    seen: Vec<u32>,
    stamp: u32,
    stack: Vec<usize>,
    cands: Vec<(f64, usize)>,
}

impl<'a> Bisector<'a> {
    /// A workspace for `net` with branch flows `flow` (MW, any sign).
    pub fn new(net: &'a Network, flow: &'a [f64], opts: &'a IslandingOptions) -> Self {
        let n = net.n_bus();
        Bisector {
            net,
            flow,
            opts,
            part: Vec::new(),
            in_part: vec![false; n],
            dist: vec![f64::INFINITY; n],
            label: vec![OUT; n],
            heap: BinaryHeap::new(),
            seen: vec![0; n],
            stamp: 0,
            stack: Vec::new(),
            cands: Vec::new(),
        }
    }

    /// Splits `part` (connected, sorted) into two, or `None` when no viable split exists.
    pub fn bisect(&mut self, part: &[usize]) -> Option<(Vec<usize>, Vec<usize>)> {
        let net = self.net;
        if part.len() < self.opts.min_split_buses
            || (net.machines_in(part) as usize) < self.opts.min_split_machines
        {
            return None;
        }
        self.part.clear();
        self.part.extend_from_slice(part);
        for &b in part {
            self.in_part[b] = true;
        }
        let best = self.best_split();
        for &b in part {
            self.in_part[b] = false;
        }
        let s = best?;
        let pick = |k: u8| part.iter().copied().filter(|&b| s.side[b] == k).collect();
        Some((pick(0), pick(1)))
    }

    fn limits(&self) -> Limits {
        let load = Network::sum(&self.net.load_mw, &self.part);
        let net_inj = Network::sum(&self.net.inj_mw, &self.part);
        let n = self.part.len();
        Limits {
            frac: self.opts.max_imbalance_fraction,
            shared_mw: net_inj.abs() / 2.0,
            min_count: ((self.opts.min_share * n as f64).ceil() as usize).max(1),
            mw_per_bus: load.max(1.0) / n as f64,
        }
    }

    /// Tries each seed pair; keeps the feasible split of least cut flow.
    fn best_split(&mut self) -> Option<Split> {
        let lim = self.limits();
        let mut best: Option<Split> = None;
        for (a, b) in self.seed_pairs() {
            let mut s = self.grow(a, b);
            self.refine(&mut s, &lim);
            let feasible = lim.cost(s.cut, s.inj, s.load, s.count) <= s.cut + 1e-9;
            if feasible && best.as_ref().is_none_or(|x| s.cut < x.cut - 1e-9) {
                best = Some(s);
            }
        }
        best
    }

    /// Dijkstra over the part by electrical length from `seeds` (label = seed's position),
    /// leaving distances in `dist` and labels in `label`.
    fn dijkstra(&mut self, seeds: &[usize]) {
        for &b in &self.part {
            self.dist[b] = f64::INFINITY;
            self.label[b] = OUT;
        }
        self.heap.clear();
        for (i, &s) in seeds.iter().enumerate() {
            self.dist[s] = 0.0;
            self.label[s] = i as u8;
            self.heap.push(Entry(0.0, s));
        }
        while let Some(Entry(d, u)) = self.heap.pop() {
            if d > self.dist[u] {
                continue;
            }
            for &(v, k) in self.net.neighbours(u) {
                let nd = d + self.net.length[k];
                if self.in_part[v] && nd < self.dist[v] {
                    self.dist[v] = nd;
                    self.label[v] = self.label[u];
                    self.heap.push(Entry(nd, v));
                }
            }
        }
    }

    /// Up to `opts.seed_pairs` generator-bus pairs, farthest first, no bus used twice.
    fn seed_pairs(&mut self) -> Vec<(usize, usize)> {
        let gens: Vec<usize> = self
            .part
            .iter()
            .copied()
            .filter(|&b| self.net.machines[b] > 0)
            .collect();
        let mut pairs = Vec::new();
        for (i, &g) in gens.iter().enumerate() {
            self.dijkstra(&[g]);
            for &h in &gens[i + 1..] {
                pairs.push((self.dist[h], g, h));
            }
        }
        pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut used = Vec::new();
        let mut out = Vec::new();
        for (_, g, h) in pairs {
            if out.len() >= self.opts.seed_pairs {
                break;
            }
            if !used.contains(&g) && !used.contains(&h) {
                used.extend([g, h]);
                out.push((g, h));
            }
        }
        out
    }

    /// Initial split: each bus joins the electrically nearer seed (connected by construction:
    /// a bus inherits the side of its parent in the shortest-path forest).
    fn grow(&mut self, a: usize, b: usize) -> Split {
        self.dijkstra(&[a, b]);
        let mut s = Split {
            side: vec![OUT; self.net.n_bus()],
            count: [0; 2],
            machines: [0; 2],
            inj: [0.0; 2],
            load: [0.0; 2],
            cut: 0.0,
        };
        for &u in &self.part {
            // Unreached buses cannot occur in a connected part; put them with seed a.
            let k = if self.label[u] == OUT {
                0
            } else {
                self.label[u]
            };
            s.side[u] = k;
            s.count[k as usize] += 1;
            s.machines[k as usize] += self.net.machines[u];
            s.inj[k as usize] += self.net.inj_mw[u];
            s.load[k as usize] += self.net.load_mw[u];
        }
        s.cut = self.cut_flow(&s.side);
        s
    }

    fn cut_flow(&self, side: &[u8]) -> f64 {
        let mut cut = 0.0;
        for &u in &self.part {
            for &(v, k) in self.net.neighbours(u) {
                if u < v && self.in_part[v] && side[u] != side[v] {
                    cut += self.flow[k].abs();
                }
            }
        }
        cut
    }

    /// Change of cut flow if `u` switches side.
    fn cut_delta(&self, s: &Split, u: usize) -> f64 {
        let mut d = 0.0;
        for &(v, k) in self.net.neighbours(u) {
            if self.in_part[v] {
                let f = self.flow[k].abs();
                d += if s.side[v] == s.side[u] { f } else { -f };
            }
        }
        d
    }

    /// Whether `u` touches the other side.
    fn on_boundary(&self, s: &Split, u: usize) -> bool {
        self.net
            .neighbours(u)
            .iter()
            .any(|&(v, _)| self.in_part[v] && s.side[v] != s.side[u])
    }

    /// Whether `u`'s side stays connected without it.
    fn side_stays_connected(&mut self, s: &Split, u: usize) -> bool {
        let k = s.side[u];
        let Some(start) = self
            .net
            .neighbours(u)
            .iter()
            .map(|&(v, _)| v)
            .find(|&v| self.in_part[v] && s.side[v] == k)
        else {
            return false;
        };
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.iter_mut().for_each(|x| *x = 0);
            self.stamp = 1;
        }
        self.seen[u] = self.stamp;
        self.seen[start] = self.stamp;
        self.stack.clear();
        self.stack.push(start);
        let mut reached = 1;
        while let Some(x) = self.stack.pop() {
            for &(v, _) in self.net.neighbours(x) {
                if self.in_part[v] && s.side[v] == k && self.seen[v] != self.stamp {
                    self.seen[v] = self.stamp;
                    reached += 1;
                    self.stack.push(v);
                }
            }
        }
        reached == s.count[k as usize] - 1
    }

    /// Cost after moving `u`, or `None` if the move would empty its side of buses or machines.
    fn moved_cost(&self, s: &Split, u: usize, lim: &Limits) -> Option<f64> {
        let (from, to) = (s.side[u] as usize, 1 - s.side[u] as usize);
        let m = self.net.machines[u];
        if s.count[from] <= 1 || (m > 0 && s.machines[from] <= m) {
            return None;
        }
        let mut inj = s.inj;
        let mut load = s.load;
        let mut count = s.count;
        inj[from] -= self.net.inj_mw[u];
        inj[to] += self.net.inj_mw[u];
        load[from] -= self.net.load_mw[u];
        load[to] += self.net.load_mw[u];
        count[from] -= 1;
        count[to] += 1;
        Some(lim.cost(s.cut + self.cut_delta(s, u), inj, load, count))
    }

    fn apply_move(&self, s: &mut Split, u: usize) {
        let (from, to) = (s.side[u] as usize, 1 - s.side[u] as usize);
        s.cut += self.cut_delta(s, u);
        s.side[u] = to as u8;
        s.count[from] -= 1;
        s.count[to] += 1;
        s.machines[from] -= self.net.machines[u];
        s.machines[to] += self.net.machines[u];
        s.inj[from] -= self.net.inj_mw[u];
        s.inj[to] += self.net.inj_mw[u];
        s.load[from] -= self.net.load_mw[u];
        s.load[to] += self.net.load_mw[u];
    }

    /// Fiduccia–Mattheyses passes: move the best unlocked boundary bus (even uphill), lock
    /// it, and keep the best prefix of each pass.
    fn refine(&mut self, s: &mut Split, lim: &Limits) {
        let mut locked = vec![false; self.net.n_bus()];
        for _ in 0..MAX_PASSES {
            let start = lim.cost(s.cut, s.inj, s.load, s.count);
            let (mut best, mut best_len, mut moves) = (start, 0usize, Vec::new());
            locked.iter_mut().for_each(|l| *l = false);
            while moves.len() - best_len <= PATIENCE {
                let Some(u) = self.pick_move(s, lim, &locked) else {
                    break;
                };
                self.apply_move(s, u);
                locked[u] = true;
                moves.push(u);
                let c = lim.cost(s.cut, s.inj, s.load, s.count);
                if c < best - 1e-9 {
                    best = c;
                    best_len = moves.len();
                }
            }
            for &u in moves[best_len..].iter().rev() {
                self.apply_move(s, u);
            }
            if best >= start - 1e-9 {
                break;
            }
        }
    }

    /// The cheapest admissible move.
    fn pick_move(&mut self, s: &Split, lim: &Limits, locked: &[bool]) -> Option<usize> {
        let mut cands = std::mem::take(&mut self.cands);
        cands.clear();
        for &u in &self.part {
            if locked[u] || !self.on_boundary(s, u) {
                continue;
            }
            if let Some(c) = self.moved_cost(s, u, lim) {
                cands.push((c, u));
            }
        }
        cands.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let pick = cands
            .iter()
            .map(|&(_, u)| u)
            .find(|&u| self.side_stays_connected(s, u));
        self.cands = cands;
        pick
    }
}
