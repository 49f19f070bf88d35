//! Islands (connected components) of the in-service bus–branch graph.
//!
//! [`Topology::new`] builds the adjacency of ALL branches once; [`Topology::islands_into`]
//! then takes branch and bus status masks and labels components by an iterative
//! depth-first search, reusing the caller's [`Islands`] buffers, so a switching event
//! costs one O(buses + branches) pass and no allocation.

use crate::case::{BusType, Case};

/// Bus–branch adjacency (CSR by bus) of every branch, in service or not.
#[derive(Debug, Clone)]
pub struct Topology {
    ptr: Vec<usize>,
    /// (neighbour bus, branch index) pairs.
    adj: Vec<(usize, usize)>,
}

/// Island labels.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Islands {
    /// Island of each bus, `None` for an out-of-service bus. Islands are numbered
    /// 0, 1, … in order of their lowest bus index.
    pub of_bus: Vec<Option<u32>>,
    /// Number of islands.
    pub count: usize,
    stack: Vec<usize>,
}

impl Islands {
    /// Bus indices of island `k`, ascending.
    pub fn buses_of(&self, k: u32) -> impl Iterator<Item = usize> + '_ {
        self.of_bus
            .iter()
            .enumerate()
            .filter(move |(_, i)| **i == Some(k))
            .map(|(b, _)| b)
    }
}

impl Topology {
    /// Builds the adjacency of `case` (branches whose bus indices are out of range are ignored).
    pub fn new(case: &Case) -> Self {
        let n = case.buses.len();
        let mut deg = vec![0usize; n + 1];
        let ok = |b: &crate::case::Branch| b.from < n && b.to < n;
        for br in case.branches.iter().filter(|b| ok(b)) {
            deg[br.from] += 1;
            deg[br.to] += 1;
        }
        let mut ptr = Vec::with_capacity(n + 1);
        let mut acc = 0;
        for d in &deg[..n] {
            ptr.push(acc);
            acc += d;
        }
        ptr.push(acc);
        let mut fill = ptr[..n].to_vec();
        let mut adj = vec![(0, 0); acc];
        for (k, br) in case.branches.iter().enumerate().filter(|(_, b)| ok(b)) {
            adj[fill[br.from]] = (br.to, k);
            fill[br.from] += 1;
            adj[fill[br.to]] = (br.from, k);
            fill[br.to] += 1;
        }
        Topology { ptr, adj }
    }

    /// Number of buses.
    pub fn n_bus(&self) -> usize {
        self.ptr.len() - 1
    }

    /// Default status masks of `case`: branches as stored, buses in service unless Isolated.
    pub fn case_status(case: &Case) -> (Vec<bool>, Vec<bool>) {
        (
            case.branches.iter().map(|b| b.in_service).collect(),
            case.buses
                .iter()
                .map(|b| b.kind != BusType::Isolated)
                .collect(),
        )
    }

    /// Islands for the given status masks (allocating convenience wrapper).
    pub fn islands(&self, branch_in_service: &[bool], bus_in_service: &[bool]) -> Islands {
        let mut out = Islands::default();
        self.islands_into(branch_in_service, bus_in_service, &mut out);
        out
    }

    /// Islands for the given status masks, written into `out` (buffers reused).
    /// A branch joins two buses only if it and both buses are in service.
    /// Panics if the masks are shorter than the branch or bus count.
    pub fn islands_into(
        &self,
        branch_in_service: &[bool],
        bus_in_service: &[bool],
        out: &mut Islands,
    ) {
        let n = self.n_bus();
        out.of_bus.clear();
        out.of_bus.resize(n, None);
        out.count = 0;
        for root in 0..n {
            if !bus_in_service[root] || out.of_bus[root].is_some() {
                continue;
            }
            let label = Some(out.count as u32);
            out.count += 1;
            out.of_bus[root] = label;
            out.stack.clear();
            out.stack.push(root);
            while let Some(b) = out.stack.pop() {
                for &(nb, k) in &self.adj[self.ptr[b]..self.ptr[b + 1]] {
                    if branch_in_service[k] && bus_in_service[nb] && out.of_bus[nb].is_none() {
                        out.of_bus[nb] = label;
                        out.stack.push(nb);
                    }
                }
            }
        }
    }
}
