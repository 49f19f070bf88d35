//! The initialisation prologue shared by the potential-source static exciters EXST1 and
//! ESST1A: the operating point they start from, their limits moved to an initial value
//! beyond them (the rule of [`widen`]: the violated limit becomes the initial value, one
//! note per moved limit) and the write of the initial states.

use super::exciter_io::{widen, ExciterInputs};
use super::{init_error, StateLayout};
use crate::dynamics::{InitError, InitVars, MachineLinks, Ports, Var};

/// The operating point a static exciter initialises at, read from the initialised machine
/// and the power flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct St1Point {
    /// Field voltage `Efd0` the machine needs, pu.
    pub efd0: f64,
    /// Terminal voltage magnitude `Ec0 = VT0`, pu.
    pub ec0: f64,
    /// Stabilizer signal `Vs0` (0 when the machine exposes none).
    pub vs0: f64,
    /// Field current `XadIfd0` (0 when not read).
    pub ifd0: f64,
}

impl St1Point {
    /// Reads the point through the exciter's `ports`/`io`; an error when a value is not finite
    /// or the terminal voltage is not positive (the output limits scale with it).
    pub fn read(
        model: &'static str,
        machine: &MachineLinks,
        ports: &Ports,
        io: &ExciterInputs,
        vars: &InitVars<'_>,
    ) -> Result<St1Point, InitError> {
        let z: Vec<f64> = ports.inputs.iter().map(|&v| vars.get(v)).collect();
        let p = St1Point {
            efd0: vars.get(machine.efd),
            ec0: z[io.vr].hypot(z[io.vi]),
            vs0: io.vs.map_or(0.0, |k| z[k]),
            ifd0: io.ifd.map_or(0.0, |k| z[k]),
        };
        if ![p.efd0, p.ec0, p.vs0, p.ifd0].iter().all(|v| v.is_finite()) || p.ec0 <= 0.0 {
            return Err(init_error(
                model,
                machine,
                format!(
                    "operating point Efd0 {}, VT0 {}, Vs0 {}, XadIfd0 {} is not usable \
                     (non-finite, or VT0 ≤ 0)",
                    p.efd0, p.ec0, p.vs0, p.ifd0
                ),
            ));
        }
        Ok(p)
    }

    /// `(VRMIN, VRMAX)` of the output limit `VT·VRMIN − off.0 ≤ Efd ≤ VT·VRMAX − off.1`,
    /// the violated one moved so that its bound equals `Efd0` (the note gives the initial
    /// value in the limit's own terms, `(Efd0 + off)/VT0`).
    pub fn widen_output(
        &self,
        notes: &mut Vec<String>,
        who: &str,
        (vrmin, vrmax): (f64, f64),
        off: (f64, f64),
    ) -> (f64, f64) {
        let names = ("VRMIN", "VRMAX");
        let hi = widen(
            notes,
            who,
            names,
            (self.efd0 + off.1) / self.ec0,
            (f64::NEG_INFINITY, vrmax),
        )
        .1;
        let lo = widen(
            notes,
            who,
            names,
            (self.efd0 + off.0) / self.ec0,
            (vrmin, f64::INFINITY),
        )
        .0;
        (lo, hi)
    }
}

/// Writes `values[slot]` into every present slot of `layout`; the exciter's states are the
/// first inputs of its `ports`.
pub fn set_states<const N: usize>(
    vars: &mut InitVars<'_>,
    ports: &Ports,
    layout: &StateLayout<N>,
    values: &[f64; N],
) {
    let Some(&Var::X(x0)) = ports.inputs.first() else {
        return;
    };
    for (slot, v) in values.iter().enumerate() {
        if let Some(i) = layout.get(slot) {
            vars.set(Var::X(x0 + i), *v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_limits_move_to_the_initial_value_in_their_own_terms() {
        let p = St1Point {
            efd0: 6.3,
            ec0: 1.05,
            vs0: 0.0,
            ifd0: 2.0,
        };
        let mut notes = Vec::new();
        // Within: VT·[0, 7] − 0.1·2 = [−0.2, 7.15] holds 6.3.
        assert_eq!(
            p.widen_output(&mut notes, "X", (0.0, 7.0), (0.2, 0.2)),
            (0.0, 7.0)
        );
        assert!(notes.is_empty());
        // Above: VRMAX = (6.3 + 0.2)/1.05, so VT0·VRMAX − 0.2 = Efd0.
        let (lo, hi) = p.widen_output(&mut notes, "X", (0.0, 6.0), (0.0, 0.2));
        assert_eq!(lo, 0.0);
        assert!((1.05 * hi - 0.2 - 6.3).abs() < 1e-12, "{hi}");
        // Below, with no KC term on the lower bound (ESST1A).
        let low = St1Point { efd0: -0.5, ..p };
        let (lo, hi) = low.widen_output(&mut notes, "X", (0.0, 6.0), (0.0, 0.2));
        assert!((1.05 * lo + 0.5).abs() < 1e-12 && hi == 6.0, "{lo} {hi}");
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes[0].contains("above VRMAX = 6: VRMAX set to it"));
        assert!(notes[1].contains("below VRMIN = 0: VRMIN set to it"));
    }
}
