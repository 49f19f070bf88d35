//! Replaying a policy path on the relay grid to record what happened over time (for plots
//! and reports): voltage envelope of the energised buses and served load.

use crate::error::SwitchError;
use crate::mdp::{MdpState, Step, World};
use crate::network::NetworkState;

/// One sample of a replayed trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TimelinePoint {
    /// Time, s.
    pub t: f64,
    /// Lowest energised-bus voltage, pu.
    pub v_min: f64,
    /// Highest energised-bus voltage, pu.
    pub v_max: f64,
    /// Served load, MVA.
    pub served_mva: f64,
    /// Stage index the point belongs to.
    pub stage: usize,
}

/// Replays `path` (policy indices; `None` for a stage in which nothing acted) from `s0`,
/// sampling every relay interval. Exogenous effects are off, so the replay is the
/// deterministic trajectory of the path.
pub fn replay(
    world: &World,
    s0: &MdpState,
    path: &[Option<usize>],
) -> Result<Vec<TimelinePoint>, SwitchError> {
    Ok(replay_states(world, s0, path, false)?.0)
}

/// [`replay`], also returning the network at `s0` and at the end of every stage that ran
/// when `network` is set (empty otherwise).
pub fn replay_states(
    world: &World,
    s0: &MdpState,
    path: &[Option<usize>],
    network: bool,
) -> Result<(Vec<TimelinePoint>, Vec<NetworkState>), SwitchError> {
    let mut w = world.worker()?;
    let mut points = vec![point(&s0.outcome, 0)];
    let mut states = Vec::new();
    if network {
        states.push(world.network_state(s0)?);
    }
    let mut s = s0.clone();
    for (k, &p) in path.iter().enumerate() {
        let mut stage_points = Vec::new();
        let observe = Some(|o: &relays::Outcome| stage_points.push(point(o, k)));
        let mut step = world.step_observed(&mut w, &s, p, None, observe)?;
        if matches!(step, Step::Unavailable) {
            let observe = Some(|o: &relays::Outcome| stage_points.push(point(o, k)));
            step = world.step_observed(&mut w, &s, None, None, observe)?;
        }
        points.extend(stage_points);
        match step {
            Step::Advanced(next, _) => s = *next,
            _ => break,
        }
        if network {
            states.push(world.network_state(&s)?);
        }
    }
    Ok((points, states))
}

fn point(o: &relays::Outcome, stage: usize) -> TimelinePoint {
    TimelinePoint {
        t: o.t,
        v_min: if o.v_min.is_finite() { o.v_min } else { 0.0 },
        v_max: if o.v_max.is_finite() { o.v_max } else { 0.0 },
        served_mva: crate::reward::counted_load_mva(o),
        stage,
    }
}
