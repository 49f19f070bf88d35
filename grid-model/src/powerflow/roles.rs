//! Bus roles for a power flow: slack, PV, PQ or de-energised, one slack set per island.

use crate::case::{BusType, Case};
use crate::network::{Islands, Topology, Ybus};

/// What a bus is in the power-flow equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BusRole {
    /// Angle and magnitude fixed; takes up the island's balance.
    Slack,
    /// Magnitude fixed at the generators' set-point; reactive output free.
    Pv,
    /// Injections fixed (load bus, or a PV bus switched at a reactive limit).
    Pq,
    /// Out of service, or in an island without generation: Vm = 0.
    Off,
}

/// Per-bus aggregates the power flow needs.
#[derive(Debug, Clone)]
pub(crate) struct BusData {
    pub role: Vec<BusRole>,
    /// Specified generation per bus (sum of in-service machines), pu.
    pub sg: Vec<(f64, f64)>,
    /// Load per bus: constant power, constant current, constant admittance (P, Q) parts.
    pub sd: Vec<[f64; 6]>,
    /// Voltage set-point of PV/slack buses (first in-service machine's VG).
    pub vset: Vec<f64>,
    /// Sum of Q limits of in-service machines per bus.
    pub qlim: Vec<(f64, f64)>,
    /// In-service machines (bus live, status on).
    pub gen_on: Vec<bool>,
    /// External bus numbers, for messages.
    pub number: Vec<u32>,
}

/// Slack choice for an island without a case slack: the in-service machine with the
/// largest PMAX, ties broken by MBASE, then by the lower generator index.
fn largest_generator(case: &Case, gens: &[usize]) -> Option<usize> {
    gens.iter().copied().reduce(|best, g| {
        let (a, b) = (&case.generators[best], &case.generators[g]);
        if (b.pmax, b.mbase) > (a.pmax, a.mbase) {
            g
        } else {
            best
        }
    })
}

impl BusData {
    pub(crate) fn new(case: &Case, ybus: &Ybus, topo: &Topology) -> Self {
        let n = case.buses.len();
        let bus_live: Vec<bool> = case
            .buses
            .iter()
            .map(|b| b.kind != BusType::Isolated)
            .collect();
        let br_live: Vec<bool> = (0..case.branches.len())
            .map(|k| ybus.branch_status(k))
            .collect();
        let islands = topo.islands(&br_live, &bus_live);
        let gen_on: Vec<bool> = case
            .generators
            .iter()
            .map(|g| g.in_service && g.bus < n && bus_live[g.bus])
            .collect();
        let mut sg = vec![(0.0, 0.0); n];
        let mut vset = vec![0.0; n];
        let mut has_gen = vec![false; n];
        let mut qlim = vec![(0.0, 0.0); n];
        for (gen, _) in case.generators.iter().zip(&gen_on).filter(|(_, on)| **on) {
            let b = gen.bus;
            sg[b].0 += gen.pg;
            sg[b].1 += gen.qg;
            qlim[b].0 += gen.qmin;
            qlim[b].1 += gen.qmax;
            if !has_gen[b] {
                vset[b] = gen.vs;
                has_gen[b] = true;
            }
        }
        let mut sd = vec![[0.0; 6]; n];
        for l in case.loads.iter().filter(|l| l.in_service && l.bus < n) {
            let d = &mut sd[l.bus];
            for (x, v) in d.iter_mut().zip([l.p, l.q, l.ip, l.iq, l.yp, l.yq]) {
                *x += v;
            }
        }
        let role = assign_roles(case, &islands, &has_gen, &gen_on);
        BusData {
            role,
            sg,
            sd,
            vset,
            qlim,
            gen_on,
            number: case.buses.iter().map(|b| b.number).collect(),
        }
    }
}

fn assign_roles(case: &Case, islands: &Islands, has_gen: &[bool], gen_on: &[bool]) -> Vec<BusRole> {
    let n = case.buses.len();
    let mut role = vec![BusRole::Off; n];
    // Per island: does it have a case slack with a machine, and its machines.
    let mut island_slack = vec![false; islands.count];
    let mut island_gens: Vec<Vec<usize>> = vec![Vec::new(); islands.count];
    for (g, gen) in case
        .generators
        .iter()
        .enumerate()
        .filter(|(g, _)| gen_on[*g])
    {
        if let Some(k) = islands.of_bus[gen.bus] {
            island_gens[k as usize].push(g);
        }
    }
    for (b, bus) in case.buses.iter().enumerate() {
        if let Some(k) = islands.of_bus[b] {
            if bus.kind == BusType::Slack && has_gen[b] {
                island_slack[k as usize] = true;
            }
        }
    }
    for (b, bus) in case.buses.iter().enumerate() {
        let Some(k) = islands.of_bus[b] else { continue };
        let k = k as usize;
        if island_gens[k].is_empty() {
            continue;
        }
        role[b] = match bus.kind {
            BusType::Slack if has_gen[b] => BusRole::Slack,
            BusType::Slack | BusType::Pv if has_gen[b] => BusRole::Pv,
            _ => BusRole::Pq,
        };
    }
    for k in 0..islands.count {
        if !island_slack[k] {
            if let Some(g) = largest_generator(case, &island_gens[k]) {
                role[case.generators[g].bus] = BusRole::Slack;
            }
        }
    }
    role
}
