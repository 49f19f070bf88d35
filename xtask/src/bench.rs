//! `cargo xtask bench`: whole-run figures of `gridswitch simulate` and ANDES.

use std::fmt::Write as _;

use anyhow::Context;

use crate::runner::{self, median, AndesTiming, RunSummary};
use crate::scenarios::BENCH;

/// Options of `cargo xtask bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Repetitions of every gridswitch run (the median is reported).
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Repetitions of every ANDES run (each takes seconds).
    #[arg(long, default_value_t = 1)]
    andes_runs: usize,
    /// Do not run ANDES even if it is installed.
    #[arg(long)]
    no_andes: bool,
    /// Only scenarios whose name contains this text.
    #[arg(long)]
    only: Option<String>,
    /// Also append the table to docs/BENCHMARKS.md.
    #[arg(long)]
    write: bool,
}

/// Medians over the repetitions of one scenario.
struct Row {
    name: &'static str,
    runs: Vec<RunSummary>,
    andes: Option<Result<Vec<AndesTiming>, String>>,
}

/// Runs the benchmarks; returns whether every gridswitch run completed.
pub fn run(args: &BenchArgs) -> anyhow::Result<bool> {
    let exe = runner::build_gridswitch()?;
    let scratch = runner::scratch_dir("bench")?;
    let with_andes = !args.no_andes && runner::andes_available();
    if !args.no_andes && !with_andes {
        eprintln!("python3 -c \"import andes\" fails: ANDES columns left empty");
    }
    let machine = runner::machine();
    let mut rows = Vec::new();
    let mut all_ok = true;
    for s in BENCH {
        if args.only.as_deref().is_some_and(|o| !s.name.contains(o)) {
            continue;
        }
        eprintln!("{} ...", s.name);
        let mut runs = Vec::new();
        for _ in 0..args.runs.max(1) {
            runs.push(runner::simulate(&exe, s, None, &scratch)?);
        }
        all_ok &= runs.iter().all(|r| r.outcome == "completed");
        let andes = with_andes.then(|| {
            (0..args.andes_runs.max(1))
                .map(|_| runner::andes(s, &scratch).map_err(|e| format!("{e:#}")))
                .collect::<Result<Vec<_>, _>>()
        });
        rows.push(Row {
            name: s.name,
            runs,
            andes,
        });
    }
    std::fs::remove_dir_all(&scratch).ok();
    let table = render(&rows, args, &machine);
    print!("{table}");
    if args.write {
        let path = runner::repo().join("docs/BENCHMARKS.md");
        let mut text = std::fs::read_to_string(&path).unwrap_or_default();
        text.push('\n');
        text.push_str(&table);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("appended to {}", path.display());
    }
    Ok(all_ok)
}

fn ms(v: f64) -> String {
    if v < 0.1 {
        format!("{:.1} ms", v * 1e3)
    } else {
        format!("{:.0} ms", v * 1e3)
    }
}

fn render(rows: &[Row], args: &BenchArgs, machine: &str) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "### `cargo xtask bench`, {}\n", runner::today());
    let _ = writeln!(
        t,
        "Machine: {machine}. gridswitch: release `gridswitch simulate --swing torque --step 1/120 \
         --summary`, {} runs each; \"sim\" is the time-domain run as the summary reports it \
         (stepping and recording, no parsing or CSV), \"setup\" parsing, power flow, build and \
         initialisation, \"process\" the whole command. ANDES 2.0.0: \
         `tools/andes_reference.py` at Newton tolerance 1e-8, {} run(s); \"TDS\" is its `TDS.run()` \
         wall time. Ratio = ANDES TDS / gridswitch sim (medians).\n",
        args.runs.max(1),
        args.andes_runs.max(1)
    );
    t.push_str(
        "| scenario | sim median (min) | setup | process median | steps | Newton its (per step) | \
         Jacobians | factorisations | ANDES TDS | ANDES process | ratio |\n",
    );
    t.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let wall: Vec<f64> = r.runs.iter().map(|s| s.wall).collect();
        let proc_: Vec<f64> = r.runs.iter().map(|s| s.process).collect();
        let min = runner::minimum(&wall);
        let last = r.runs.last().cloned().unwrap_or_default();
        let per_step = last.newton as f64 / last.steps.max(1) as f64;
        let outcome = if last.outcome == "completed" {
            String::new()
        } else {
            format!(" ({})", last.outcome)
        };
        let (a_tds, a_proc, ratio) = match &r.andes {
            None => ("–".into(), "–".into(), "–".into()),
            Some(Err(e)) => (
                format!("failed: {}", e.lines().next().unwrap_or("")),
                "–".into(),
                "–".into(),
            ),
            Some(Ok(a)) => {
                let tds = median(&a.iter().map(|x| x.tds).collect::<Vec<_>>());
                let pr = median(&a.iter().map(|x| x.process).collect::<Vec<_>>());
                (
                    format!("{tds:.2} s"),
                    format!("{pr:.2} s"),
                    format!("{:.0}×", tds / median(&wall)),
                )
            }
        };
        let _ = writeln!(
            t,
            "| {}{outcome} | {} ({}) | {} | {} | {} | {} ({per_step:.2}) | {} | {} | {a_tds} | {a_proc} | {ratio} |",
            r.name,
            ms(median(&wall)),
            ms(min),
            ms(median(&r.runs.iter().map(|s| s.build).collect::<Vec<_>>())),
            ms(median(&proc_)),
            last.steps,
            last.newton,
            last.jacobians,
            last.factorizations,
        );
    }
    t
}
