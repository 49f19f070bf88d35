//! Outcome metrics at any time: served load, the losses the paper's Table 2 counts, and
//! whether every energised bus is inside the acceptable voltage band.

use std::fmt;

use grid_model::dynamics::sim::CollapseCause;
use grid_model::BranchKind;

use crate::sample::{GridInfo, Sample};
use crate::settings::BandSettings;

/// The state of the system as the paper's tables report it. Losses count from the start
/// of the simulation (the initiating outages included).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Outcome {
    /// Time, s.
    pub t: f64,
    /// Operational load: nominal demand still served on energised buses, MVA.
    pub served_mva: f64,
    /// Nominal demand of all loads in service at the start, MVA.
    pub total_mva: f64,
    /// Buses energised at the start and no longer.
    pub buses_lost: usize,
    /// Machines out of service or on a de-energised bus.
    pub generators_lost: usize,
    /// Loads that serve nothing any more.
    pub full_loads_lost: usize,
    /// Lines out of the network or with a de-energised end.
    pub lines_lost: usize,
    /// Transformers out of the network or with a de-energised end.
    pub transformers_lost: usize,
    /// Islands (including de-energised ones).
    pub islands: usize,
    /// Lowest voltage of an energised bus, pu.
    pub v_min: f64,
    /// Highest voltage of an energised bus, pu.
    pub v_max: f64,
    /// Energised buses outside the band.
    pub buses_out_of_band: usize,
    /// Every energised bus within the band and no collapse (the paper's B).
    pub band_ok: bool,
    /// The simulation collapsed (numerically, or by a collapse criterion).
    pub collapsed: bool,
    /// Why it collapsed (`None` when it did not, and in records written before the field).
    #[serde(default)]
    pub collapse_cause: Option<CollapseCause>,
}

/// Smallest served fraction still counted as a load in service.
const SERVED_EPS: f64 = 1e-9;

impl Outcome {
    /// Metrics of sample `s` (`collapse_cause` is left `None` for the caller to fill).
    pub fn of_sample(grid: &GridInfo, s: &Sample, band: &BandSettings, collapsed: bool) -> Self {
        let mut served = 0.0;
        let mut loads_lost = 0;
        for (k, l) in grid.loads.iter().enumerate().filter(|(_, l)| l.s_mva > 0.0) {
            let frac = if s.bus_live[l.bus] {
                s.load_scale[k]
            } else {
                0.0
            };
            served += l.s_mva * frac;
            loads_lost += usize::from(frac <= SERVED_EPS);
        }
        let buses_lost = (0..grid.bus_number.len())
            .filter(|&b| grid.bus_live0[b] && !s.bus_live[b])
            .count();
        let (mut lines, mut trafos) = (0, 0);
        for (k, br) in grid.branches.iter().enumerate() {
            let lost = !s.branch_on[k] || !s.bus_live[br.from] || !s.bus_live[br.to];
            if grid.branch_on0[k] && lost {
                match br.kind {
                    BranchKind::Line => lines += 1,
                    BranchKind::Transformer => trafos += 1,
                }
            }
        }
        let (mut v_min, mut v_max, mut out) = (f64::INFINITY, f64::NEG_INFINITY, 0);
        let live_vm = s.bus_vm.iter().zip(&s.bus_live).filter(|(_, l)| **l);
        for (&vm, _) in live_vm {
            v_min = v_min.min(vm);
            v_max = v_max.max(vm);
            out += usize::from(!(band.vmin_pu..=band.vmax_pu).contains(&vm));
        }
        let islands = s
            .island
            .iter()
            .flatten()
            .map(|&i| i as usize + 1)
            .max()
            .unwrap_or(0);
        Outcome {
            t: s.t,
            served_mva: served,
            total_mva: grid.total_load_mva(),
            buses_lost,
            generators_lost: s.machine_on.iter().filter(|on| !**on).count(),
            full_loads_lost: loads_lost,
            lines_lost: lines,
            transformers_lost: trafos,
            islands,
            v_min,
            v_max,
            buses_out_of_band: out,
            band_ok: out == 0 && !collapsed,
            collapsed,
            collapse_cause: None,
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let yes = |b: bool| if b { "YES" } else { "NO" };
        writeln!(f, "outcome at t = {:.2} s", self.t)?;
        writeln!(
            f,
            "  operational load      {:8.1} MVA of {:.1}",
            self.served_mva, self.total_mva
        )?;
        writeln!(f, "  system saved (B)      {}", yes(self.band_ok))?;
        writeln!(f, "  buses lost            {}", self.buses_lost)?;
        writeln!(f, "  generators lost       {}", self.generators_lost)?;
        writeln!(f, "  full loads lost       {}", self.full_loads_lost)?;
        writeln!(
            f,
            "  lines lost            {} (+ {} transformers)",
            self.lines_lost, self.transformers_lost
        )?;
        writeln!(f, "  islands               {}", self.islands)?;
        writeln!(
            f,
            "  energised V range     {:.4} – {:.4} pu ({} buses outside the band)",
            self.v_min, self.v_max, self.buses_out_of_band
        )?;
        write!(f, "  collapsed             {}", yes(self.collapsed))?;
        match &self.collapse_cause {
            Some(c) => write!(f, " ({c})"),
            None => Ok(()),
        }
    }
}
