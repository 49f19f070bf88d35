//! Trajectories: named columns over time, their CSV form, and the comparison against a
//! reference run (interpolated onto the reference's time points, leaving out points near
//! events, angles taken relative to the centre of the compared machines).

use std::fmt::Write as _;
use std::path::Path;

use crate::io::ParseError;

/// A trajectory: `t` plus named columns sampled at the same instants.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Column names, without `t`.
    pub names: Vec<String>,
    /// Time points, s (event instants appear twice: before and after).
    pub t: Vec<f64>,
    /// Row-major values, `t.len() × names.len()`.
    pub values: Vec<f64>,
}

impl Trajectory {
    /// An empty trajectory with the given columns.
    pub fn new(names: Vec<String>) -> Self {
        Trajectory {
            names,
            ..Default::default()
        }
    }

    /// Appends a row (its length must equal the number of columns).
    pub fn push(&mut self, t: f64, row: &[f64]) {
        debug_assert_eq!(row.len(), self.names.len());
        self.t.push(t);
        self.values.extend_from_slice(row);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Index of column `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of column `c`.
    pub fn column(&self, c: usize) -> impl Iterator<Item = f64> + '_ {
        let n = self.names.len();
        self.values.iter().skip(c).step_by(n).copied()
    }

    /// Writes the CSV form (header `t,<names>`, one row per time point).
    pub fn write_csv(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut line = String::from("t");
        for n in &self.names {
            line.push(',');
            line.push_str(n);
        }
        writeln!(out, "{line}")?;
        let n = self.names.len();
        for (r, t) in self.t.iter().enumerate() {
            line.clear();
            let _ = write!(line, "{t}");
            for v in &self.values[r * n..(r + 1) * n] {
                let _ = write!(line, ",{v}");
            }
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// Reads a CSV written by [`Trajectory::write_csv`] or by the reference tools.
    pub fn read_csv(path: &Path) -> Result<Self, ParseError> {
        let text = std::fs::read_to_string(path).map_err(|e| ParseError {
            file: path.to_path_buf(),
            line: 0,
            field: "file".into(),
            message: e.to_string(),
        })?;
        Self::parse_csv(&text, path)
    }

    /// Parses CSV text (`file` names it in errors).
    pub fn parse_csv(text: &str, file: &Path) -> Result<Self, ParseError> {
        let err = |line: usize, field: &str, message: String| ParseError {
            file: file.to_path_buf(),
            line,
            field: field.to_string(),
            message,
        };
        let mut lines = text.lines().enumerate();
        let (_, header) = lines
            .next()
            .ok_or_else(|| err(1, "header", "empty file".into()))?;
        let mut cols = header.split(',').map(|s| s.trim().to_string());
        if cols.next().as_deref() != Some("t") {
            return Err(err(1, "header", "first column must be `t`".into()));
        }
        let mut traj = Trajectory::new(cols.collect());
        let n = traj.names.len();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let mut row = Vec::with_capacity(n + 1);
            for (c, field) in line.split(',').enumerate() {
                let v: f64 = field.trim().parse().map_err(|_| {
                    let name = if c == 0 {
                        "t"
                    } else {
                        traj.names.get(c - 1).map_or("?", |s| s)
                    };
                    err(
                        i + 1,
                        name,
                        format!("expected a number, found `{}`", field.trim()),
                    )
                })?;
                row.push(v);
            }
            if row.len() != n + 1 {
                return Err(err(
                    i + 1,
                    "row",
                    format!("expected {} fields, found {}", n + 1, row.len()),
                ));
            }
            traj.push(row[0], &row[1..]);
        }
        Ok(traj)
    }

    /// Linear interpolation of column `c` at time `t` (times must be non-decreasing; at a
    /// repeated instant the later value is used).
    pub fn interp(&self, c: usize, t: f64) -> f64 {
        let n = self.names.len();
        let at = |r: usize| self.values[r * n + c];
        let k = self.t.partition_point(|&ti| ti <= t);
        if k == 0 {
            return at(0);
        }
        if k >= self.t.len() {
            return at(self.t.len() - 1);
        }
        let (t0, t1) = (self.t[k - 1], self.t[k]);
        if t1 <= t0 {
            return at(k);
        }
        let w = (t - t0) / (t1 - t0);
        at(k - 1) * (1.0 - w) + at(k) * w
    }
}

/// Largest differences between a trajectory and a reference.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Largest |Δω|, pu, and the machine column suffix where it occurs.
    pub omega: (f64, String),
    /// Largest |ΔV|, pu, and the bus.
    pub voltage: (f64, String),
    /// Largest |Δ(δ − δ_mean)|, rad, and the machine.
    pub delta_coi: (f64, String),
    /// Reference columns the trajectory lacks.
    pub missing: Vec<String>,
    /// Reference points compared.
    pub points: usize,
}

impl Comparison {
    /// Whether every gap is within its tolerance and no column is missing.
    pub fn within(&self, tol_omega: f64, tol_v: f64, tol_delta: f64) -> bool {
        self.missing.is_empty()
            && self.omega.0 <= tol_omega
            && self.voltage.0 <= tol_v
            && self.delta_coi.0 <= tol_delta
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "max |Δω| = {:.2e} pu (omega_{}), max |ΔV| = {:.2e} pu (V_{}), max |Δ(δ−δ_COI)| = {:.2e} rad (delta_{}), {} points",
            self.omega.0, self.omega.1, self.voltage.0, self.voltage.1, self.delta_coi.0,
            self.delta_coi.1, self.points
        )?;
        if !self.missing.is_empty() {
            write!(f, ", missing columns: {}", self.missing.join(" "))?;
        }
        Ok(())
    }
}

/// Compares `ours` with `reference` on the reference's time points inside our span, leaving
/// out points within `window` seconds of any time in `events`, and machines whose suffix is
/// in `skip` (tripped units). Angles are compared relative to the mean of the compared
/// machines' angles at each instant (the reference tools' "COI").
pub fn compare(
    reference: &Trajectory,
    ours: &Trajectory,
    events: &[f64],
    window: f64,
    skip: &[&str],
) -> Comparison {
    let mut cmp = Comparison::default();
    let (t_lo, t_hi) = match (ours.t.first(), ours.t.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return cmp,
    };
    let keep: Vec<usize> = (0..reference.len())
        .filter(|&r| {
            let t = reference.t[r];
            t >= t_lo && t <= t_hi && events.iter().all(|e| (t - e).abs() > window)
        })
        .collect();
    cmp.points = keep.len();
    // Machine ID 1 may or may not be spelled out (`omega_23` vs `omega_23_1`).
    let find = |name: &str| {
        ours.column_index(name)
            .or_else(|| ours.column_index(&format!("{name}_1")))
            .or_else(|| name.strip_suffix("_1").and_then(|n| ours.column_index(n)))
    };
    let mut machines = Vec::new();
    for (c, name) in reference.names.iter().enumerate() {
        let Some(suffix) = name.strip_prefix("omega_") else {
            continue;
        };
        if skip.contains(&suffix) {
            continue;
        }
        let (Some(o), Some(d), Some(dr)) = (
            find(name),
            find(&format!("delta_{suffix}")),
            reference.column_index(&format!("delta_{suffix}")),
        ) else {
            cmp.missing.push(suffix.to_string());
            continue;
        };
        machines.push((suffix.to_string(), c, o, dr, d));
    }
    let nref = reference.names.len();
    let rv = |r: usize, c: usize| reference.values[r * nref + c];
    for &r in &keep {
        let t = reference.t[r];
        let mut sum_ref = 0.0;
        let mut sum_our = 0.0;
        for (suffix, c, o, _, _) in &machines {
            let gap = (ours.interp(*o, t) - rv(r, *c)).abs();
            if gap > cmp.omega.0 {
                cmp.omega = (gap, suffix.clone());
            }
        }
        for (_, _, _, dr, d) in &machines {
            sum_ref += rv(r, *dr);
            sum_our += ours.interp(*d, t);
        }
        let m = machines.len().max(1) as f64;
        for (suffix, _, _, dr, d) in &machines {
            let gap = ((ours.interp(*d, t) - sum_our / m) - (rv(r, *dr) - sum_ref / m)).abs();
            if gap > cmp.delta_coi.0 {
                cmp.delta_coi = (gap, suffix.clone());
            }
        }
    }
    for (c, name) in reference.names.iter().enumerate() {
        let Some(bus) = name.strip_prefix("V_") else {
            continue;
        };
        let Some(oc) = find(name) else {
            cmp.missing.push(name.clone());
            continue;
        };
        for &r in &keep {
            let gap = (ours.interp(oc, reference.t[r]) - rv(r, c)).abs();
            if gap > cmp.voltage.0 {
                cmp.voltage = (gap, bus.to_string());
            }
        }
    }
    cmp
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(shift: f64) -> Trajectory {
        let mut t = Trajectory::new(vec![
            "delta_1".into(),
            "omega_1".into(),
            "delta_2".into(),
            "omega_2".into(),
            "V_1".into(),
        ]);
        for k in 0..=100 {
            let s = k as f64 * 0.01;
            t.push(
                s,
                &[s + shift, 1.0 + 0.01 * s, -s + shift, 1.0, 1.0 + shift],
            );
        }
        t
    }

    #[test]
    fn csv_round_trip_and_interp() {
        let a = traj(0.0);
        let mut buf = Vec::new();
        a.write_csv(&mut buf).unwrap();
        let b = Trajectory::parse_csv(std::str::from_utf8(&buf).unwrap(), Path::new("x")).unwrap();
        assert_eq!(a, b);
        assert!((a.interp(0, 0.555) - 0.555).abs() < 1e-12);
    }

    #[test]
    fn angle_offsets_cancel_and_gaps_are_found() {
        let cmp = compare(&traj(0.0), &traj(0.3), &[], 0.0, &[]);
        assert!(cmp.delta_coi.0 < 1e-12, "common angle shift must cancel");
        assert!((cmp.voltage.0 - 0.3).abs() < 1e-12);
        assert!(cmp.missing.is_empty());
    }

    #[test]
    fn bad_csv_names_line_and_field() {
        let e = Trajectory::parse_csv("t,a\n0,1\n1,x\n", Path::new("f.csv")).unwrap_err();
        assert_eq!(e.to_string(), "f.csv:3: a: expected a number, found `x`");
    }
}
