//! The bus–branch graph the partitioner works on, with base-case injections from a DC
//! power flow and per-branch electrical lengths.

use grid_model::network::Topology;
use grid_model::powerflow::solve_dc;
use grid_model::{BusType, Case};

use crate::error::IslandingError;

/// In-service graph of a case with the data the bisection needs.
#[derive(Debug, Clone)]
pub(crate) struct Network {
    /// CSR adjacency by bus: `adj[ptr[b]..ptr[b+1]]` = (neighbour, branch).
    pub ptr: Vec<usize>,
    /// (neighbour bus, branch index) pairs of in-service branches.
    pub adj: Vec<(usize, usize)>,
    /// Electrical length |z| = |r + jx| of every branch, pu.
    pub length: Vec<f64>,
    /// Net injection per bus (generation − load − shunt G) at the base-case DC dispatch, MW.
    pub inj_mw: Vec<f64>,
    /// Active load per bus at 1 pu, MW.
    pub load_mw: Vec<f64>,
    /// In-service generators per bus.
    pub machines: Vec<u32>,
    /// Energised islands of the base case (those with a machine), each sorted.
    pub base_parts: Vec<Vec<usize>>,
}

/// Whether bus `b` takes part in the graph.
fn bus_ok(case: &Case, b: usize) -> bool {
    case.buses[b].kind != BusType::Isolated
}

impl Network {
    /// Builds the graph of `case` and solves its base-case DC power flow.
    pub fn new(case: &Case) -> Result<Self, IslandingError> {
        let n = case.buses.len();
        let mva = case.base_mva;
        let mut deg = vec![0usize; n];
        let live = |k: usize| {
            let br = &case.branches[k];
            br.in_service && br.from != br.to && bus_ok(case, br.from) && bus_ok(case, br.to)
        };
        for k in (0..case.branches.len()).filter(|&k| live(k)) {
            deg[case.branches[k].from] += 1;
            deg[case.branches[k].to] += 1;
        }
        let mut ptr = vec![0usize; n + 1];
        for b in 0..n {
            ptr[b + 1] = ptr[b] + deg[b];
        }
        let mut fill = ptr.clone();
        let mut adj = vec![(0, 0); ptr[n]];
        for k in (0..case.branches.len()).filter(|&k| live(k)) {
            let (f, t) = (case.branches[k].from, case.branches[k].to);
            adj[fill[f]] = (t, k);
            fill[f] += 1;
            adj[fill[t]] = (f, k);
            fill[t] += 1;
        }
        let length = case
            .branches
            .iter()
            .map(|br| br.r.hypot(br.x).max(1e-6))
            .collect();
        let dc = solve_dc(case)?;
        let mut load_mw = vec![0.0; n];
        let mut inj_mw: Vec<f64> = dc.p_slack.iter().map(|p| p * mva).collect();
        let mut machines = vec![0u32; n];
        for g in case.generators.iter().filter(|g| g.in_service && g.bus < n) {
            inj_mw[g.bus] += g.pg * mva;
            machines[g.bus] += 1;
        }
        for l in case.loads.iter().filter(|l| l.in_service && l.bus < n) {
            load_mw[l.bus] += l.p_at(1.0) * mva;
            inj_mw[l.bus] -= l.p_at(1.0) * mva;
        }
        for s in case.shunts.iter().filter(|s| s.in_service && s.bus < n) {
            inj_mw[s.bus] -= s.g * mva;
        }
        let mut net = Network {
            ptr,
            adj,
            length,
            inj_mw,
            load_mw,
            machines,
            base_parts: Vec::new(),
        };
        net.base_parts = net.energised_islands(case, &[]);
        if net.base_parts.is_empty() {
            return Err(IslandingError::NoMachine);
        }
        Ok(net)
    }

    /// Number of buses.
    pub fn n_bus(&self) -> usize {
        self.ptr.len() - 1
    }

    /// Neighbours of `b` as (bus, branch).
    pub fn neighbours(&self, b: usize) -> &[(usize, usize)] {
        &self.adj[self.ptr[b]..self.ptr[b + 1]]
    }

    /// Islands (each sorted, ordered by first bus) of the case with the branches `opened`
    /// out of service, keeping only islands with an in-service machine.
    pub fn energised_islands(&self, case: &Case, opened: &[usize]) -> Vec<Vec<usize>> {
        let (mut branch_on, bus_on) = Topology::case_status(case);
        for &k in opened {
            if let Some(on) = branch_on.get_mut(k) {
                *on = false;
            }
        }
        let islands = Topology::new(case).islands(&branch_on, &bus_on);
        let mut parts = vec![Vec::new(); islands.count];
        for (b, isl) in islands.of_bus.iter().enumerate() {
            if let Some(i) = isl {
                parts[*i as usize].push(b);
            }
        }
        parts.retain(|p| p.iter().any(|&b| self.machines[b] > 0));
        parts
    }

    /// Sum of a per-bus quantity over a part.
    pub fn sum(values: &[f64], part: &[usize]) -> f64 {
        part.iter().map(|&b| values[b]).sum()
    }

    /// In-service machines in a part.
    pub fn machines_in(&self, part: &[usize]) -> u32 {
        part.iter().map(|&b| self.machines[b]).sum()
    }
}

/// Active flow (from end, MW) of every branch with `opened` out of service, by DC power flow.
pub(crate) fn dc_flows_mw(case: &Case, opened: &[usize]) -> Result<Vec<f64>, IslandingError> {
    let mut cut = case.clone();
    for &k in opened {
        if let Some(br) = cut.branches.get_mut(k) {
            br.in_service = false;
        }
    }
    let dc = solve_dc(&cut)?;
    Ok(dc.p_from.iter().map(|p| p * case.base_mva).collect())
}
