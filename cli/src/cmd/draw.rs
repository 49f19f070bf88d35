//! `gridswitch draw`: a network diagram of a case, as given or at a recorded state of a
//! `reproduce` or `switch` run, to SVG or PNG.

use std::time::Instant;

use anyhow::{bail, Context};
use grid_model::io::dyr::read_dyr;
use grid_model::io::read_case;

use super::Outcome;
use crate::args::DrawArgs;
use crate::netdraw::{self, Diagram, Pick};

/// Runs the command.
pub fn run(a: &DrawArgs) -> anyhow::Result<Outcome> {
    let case = read_case(&a.case).with_context(|| format!("reading {}", a.case.display()))?;
    let models = match &a.dyr {
        Some(p) => {
            let d = read_dyr(p, &case).with_context(|| format!("reading {}", p.display()))?;
            Some(netdraw::machine_models(&case, &d))
        }
        None => None,
    };
    let state = match &a.state {
        Some(path) => {
            let pick = match (a.stage, a.sequence) {
                (_, Some(n)) => Pick::Sequence(n),
                (k, None) => Pick::Stage(k.unwrap_or(0)),
            };
            let s = netdraw::read_state(path, a.scenario.as_deref(), pick)?;
            netdraw::check_state(&case, &s)
                .with_context(|| format!("{} against {}", path.display(), a.case.display()))?;
            Some(s)
        }
        None if a.stage.is_some() || a.sequence.is_some() || a.scenario.is_some() => {
            bail!("--stage, --sequence and --scenario pick a state of --state results.json")
        }
        None => None,
    };
    let t0 = Instant::now();
    let layout = netdraw::layout_for(&case, a.coords.as_deref(), a.seed)?;
    let t_layout = t0.elapsed().as_secs_f64();
    let title = a
        .title
        .clone()
        .unwrap_or_else(|| match (&state, a.stage, a.sequence) {
            (None, ..) => case.name.clone(),
            (Some(_), _, Some(n)) => format!("{}: final state of sequence {n}", case.name),
            (Some(_), k, None) => format!("{}: stage {}", case.name, k.unwrap_or(0)),
        });
    let svg = netdraw::draw(&Diagram {
        case: &case,
        layout: &layout,
        state: state.as_ref(),
        title: &title,
        machine_models: models.as_deref(),
    });
    svg.save(&a.out)?;
    println!(
        "{}: {} buses drawn to {} (layout {:.2} s{}, total {:.2} s)",
        case.name,
        case.buses.len(),
        a.out.display(),
        t_layout,
        if a.coords.is_some() {
            " from coordinates"
        } else {
            ""
        },
        t0.elapsed().as_secs_f64()
    );
    Ok(Outcome::Success)
}
