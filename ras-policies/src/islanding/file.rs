//! The cut-set file: islanding levels in JSON with external bus numbers and branches named
//! by from/to/ckt, written by `gridswitch islands` and accepted from users after validation.

use std::collections::HashSet;

use grid_model::case::Branch;
use grid_model::Case;

use super::network::{dc_flows_mw, Network};
use super::{evaluate, IslandingLevels};
use crate::error::IslandingError;

/// A branch by its end bus numbers and circuit.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct BranchRef {
    /// From bus number.
    pub from: u32,
    /// To bus number.
    pub to: u32,
    /// Circuit identifier; may be omitted when a single branch joins the buses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ckt: Option<String>,
}

/// One level in the file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LevelFile {
    /// Branches to open at this level (listing earlier levels' branches again is allowed).
    pub cut_branches: Vec<BranchRef>,
    /// The islands after this level, as bus numbers.
    pub parts: Vec<Vec<u32>>,
    /// Imbalance per part, MW (informative: recomputed on load).
    #[serde(default)]
    pub imbalance_mw: Vec<f64>,
    /// Cut flow, MW (informative: recomputed on load).
    #[serde(default)]
    pub cut_flow_mw: f64,
}

/// The cut-set file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IslandingFile {
    /// Case name (informative).
    #[serde(default)]
    pub case: String,
    /// Levels in order of application.
    pub levels: Vec<LevelFile>,
}

/// `FROM-TO(CKT)` with bus numbers.
pub(crate) fn branch_name(case: &Case, br: &Branch) -> String {
    let num = |b: usize| case.buses.get(b).map_or(0, |x| x.number);
    format!("{}-{}({})", num(br.from), num(br.to), br.ckt.trim())
}

fn mismatch(detail: String) -> IslandingError {
    IslandingError::CaseMismatch(detail)
}

impl IslandingLevels {
    /// The file form, with external numbers. Errors if an index is not in `case`.
    pub fn to_file(&self, case: &Case) -> Result<IslandingFile, IslandingError> {
        let number = |b: usize| {
            case.buses
                .get(b)
                .map(|x| x.number)
                .ok_or_else(|| mismatch(format!("bus index {b}")))
        };
        let mut levels = Vec::new();
        for lv in &self.levels {
            let mut cut = Vec::new();
            for &k in &lv.cut_branches {
                let br = case
                    .branches
                    .get(k)
                    .ok_or_else(|| mismatch(format!("branch index {k}")))?;
                cut.push(BranchRef {
                    from: number(br.from)?,
                    to: number(br.to)?,
                    ckt: Some(br.ckt.trim().to_string()),
                });
            }
            let parts = lv
                .parts
                .iter()
                .map(|p| p.iter().map(|&b| number(b)).collect())
                .collect::<Result<_, _>>()?;
            levels.push(LevelFile {
                cut_branches: cut,
                parts,
                imbalance_mw: lv.imbalance_mw.clone(),
                cut_flow_mw: lv.cut_flow_mw,
            });
        }
        Ok(IslandingFile {
            case: case.name.clone(),
            levels,
        })
    }

    /// Pretty JSON of [`IslandingLevels::to_file`].
    pub fn to_json(&self, case: &Case) -> Result<String, IslandingError> {
        Ok(serde_json::to_string_pretty(&self.to_file(case)?)?)
    }

    /// Parses and validates a cut-set file against `case` (see [`IslandingLevels::from_file`]).
    pub fn from_json(text: &str, case: &Case) -> Result<Self, IslandingError> {
        let file: IslandingFile = serde_json::from_str(text)?;
        Self::from_file(&file, case)
    }

    /// Validates a cut-set file: every branch and bus exists, opening the cuts of levels
    /// 1..=L on the base case gives exactly the stated parts of level L (among the base
    /// case's energised islands), and every part has an in-service machine. Imbalances and
    /// cut flows are recomputed.
    pub fn from_file(file: &IslandingFile, case: &Case) -> Result<Self, IslandingError> {
        let net = Network::new(case)?;
        let mut opened: Vec<usize> = Vec::new();
        let mut levels = Vec::new();
        for (i, lf) in file.levels.iter().enumerate() {
            let level = i + 1;
            let mut cut = Vec::new();
            for r in &lf.cut_branches {
                let k = resolve_branch(case, level, r)?;
                if !opened.contains(&k) && !cut.contains(&k) {
                    cut.push(k);
                }
            }
            let flows = dc_flows_mw(case, &opened)?;
            opened.extend(cut.iter().copied());
            let parts = check_parts(case, &net, level, &lf.parts, &opened)?;
            levels.push(evaluate(&net, &flows, cut, parts));
        }
        Ok(IslandingLevels { levels })
    }
}

fn resolve_branch(case: &Case, level: usize, r: &BranchRef) -> Result<usize, IslandingError> {
    let unknown = || IslandingError::UnknownBranch {
        level,
        from: r.from,
        to: r.to,
        ckt: r.ckt.clone(),
    };
    let (Some(f), Some(t)) = (case.bus_idx(r.from), case.bus_idx(r.to)) else {
        return Err(unknown());
    };
    let ckt = r.ckt.as_deref().map(str::trim);
    let hits: Vec<usize> = (0..case.branches.len())
        .filter(|&k| {
            let br = &case.branches[k];
            ((br.from == f && br.to == t) || (br.from == t && br.to == f))
                && ckt.is_none_or(|c| br.ckt.trim() == c)
        })
        .collect();
    match hits.as_slice() {
        [] => Err(unknown()),
        [k] => Ok(*k),
        _ => Err(IslandingError::AmbiguousBranch {
            level,
            from: r.from,
            to: r.to,
        }),
    }
}

/// Checks the stated parts against the islands of the base case with `opened` open.
fn check_parts(
    case: &Case,
    net: &Network,
    level: usize,
    stated: &[Vec<u32>],
    opened: &[usize],
) -> Result<Vec<Vec<usize>>, IslandingError> {
    let bad = |detail: String| IslandingError::PartsMismatch { level, detail };
    let energised: HashSet<usize> = net.base_parts.iter().flatten().copied().collect();
    let islands = net.energised_islands(case, opened);
    let mut island_of = vec![usize::MAX; case.buses.len()];
    for (i, isl) in islands.iter().enumerate() {
        for &b in isl {
            island_of[b] = i;
        }
    }
    let mut seen = HashSet::new();
    let mut parts = Vec::new();
    for p in stated {
        let mut part = Vec::with_capacity(p.len());
        for &num in p {
            let b = case
                .bus_idx(num)
                .ok_or(IslandingError::UnknownBus { level, bus: num })?;
            if !seen.insert(b) {
                return Err(bad(format!("bus {num} is listed twice")));
            }
            if !energised.contains(&b) {
                return Err(bad(format!("bus {num} is not energised in the base case")));
            }
            part.push(b);
        }
        part.sort_unstable();
        let Some(&first) = part.first() else {
            return Err(bad("an empty part".into()));
        };
        if net.machines_in(&part) == 0 {
            return Err(IslandingError::PartWithoutMachine {
                level,
                bus: case.buses[first].number,
            });
        }
        let isl = island_of[first];
        if isl == usize::MAX || islands[isl] != part {
            return Err(bad(describe_difference(case, &part, &islands, &island_of)));
        }
        parts.push(part);
    }
    if let Some(&b) = energised.iter().filter(|b| !seen.contains(*b)).min() {
        return Err(bad(format!("bus {} is in no part", case.buses[b].number)));
    }
    Ok(parts)
}

/// Why a stated part is not an island after the cut.
fn describe_difference(
    case: &Case,
    part: &[usize],
    islands: &[Vec<usize>],
    island_of: &[usize],
) -> String {
    let num = |b: usize| case.buses[b].number;
    let first = part[0];
    if let Some(&b) = part.iter().find(|&&b| island_of[b] != island_of[first]) {
        return format!(
            "the part with buses {} and {} is not one island after the cut: they are separated",
            num(first),
            num(b)
        );
    }
    let isl = island_of[first];
    match islands.get(isl).and_then(|i| i.iter().find(|b| !part.contains(b))) {
        Some(&b) => format!(
            "the part containing bus {} is not an island after the cut: bus {} is still connected to it",
            num(first),
            num(b)
        ),
        None => format!("the part containing bus {} is not an island", num(first)),
    }
}
