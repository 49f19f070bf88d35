//! `gridswitch sweep`: policy switching over a list of contingencies (all N-1, all N-2 or
//! random N-2), one JSON line per contingency, with shards, resume and a progress bar.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use grid_model::io::dyr::read_dyr;
use grid_model::io::read_case;
use indicatif::ProgressBar;
use policy_switch::{
    at_points, contingency_list, pending, run_sweep, ContingencySet, JsonlWriter, OperatingPoint,
    OutcomeType, Shard, SweepConfig, SweepRecord, SwitchConfig,
};

use super::Outcome;
use crate::args::SweepArgs;
use crate::engine::{load_scales, progress, renewable_shares, Common, OpNoise};

/// Runs `gridswitch sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let set: ContingencySet = args.contingencies.parse()?;
    let shard = match &args.shard {
        Some(s) => s.parse::<Shard>()?,
        None => Shard::ALL,
    };
    let jobs = match args.jobs {
        Some(0) => bail!("--jobs must be ≥ 1"),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let stages = stages(args)?;
    if !(args.t_trip.is_finite() && args.t_trip >= 0.0) {
        bail!("--t-trip must be a time ≥ 0");
    }
    let case = read_case(&args.case).with_context(|| format!("reading {}", args.case.display()))?;
    let dyn_data =
        read_dyr(&args.dyr, &case).with_context(|| format!("reading {}", args.dyr.display()))?;
    let points = operating_points(args)?;
    let list = at_points(&contingency_list(&case, set, args.engine.seed)?, &points);
    // Parquet results are written at the end from a JSON Lines file beside them, which
    // carries resume and survives a kill.
    let parquet_out = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    let jsonl = if parquet_out {
        let mut p = args.out.clone().into_os_string();
        p.push(".jsonl");
        std::path::PathBuf::from(p)
    } else {
        args.out.clone()
    };
    let (writer, done) = JsonlWriter::open(&jsonl, args.resume)?;
    if let Some(r) = done.iter().find(|r| r.budget != args.engine.budget) {
        bail!(
            "{} holds results of the rollout budget {} (record {}), not {}: resume with the same --budget",
            jsonl.display(),
            r.budget,
            r.index,
            args.engine.budget
        );
    }
    let todo = pending(&list, shard, &done)?;
    let common = Common::new(&case, &args.policies, &args.engine, t0)?.with_stages(stages);
    let noise = OpNoise {
        sigma: args.op_noise,
        seed: args.engine.seed,
    };
    let bases = common.bases(&case, &dyn_data, &points, noise, t0);
    progress(
        &format!(
            "{} tasks ({} operating points), shard {}/{}: {} to run ({} already in {}), {} stages, {jobs} threads",
            list.len(),
            points.len(),
            shard.index,
            shard.count,
            todo.len(),
            done.len(),
            jsonl.display(),
            stages
        ),
        t0,
    );
    let cfg = SweepConfig {
        switch: SwitchConfig {
            rollouts: args.engine.rollouts,
            seed: args.engine.seed,
            budget: args.engine.budget,
        },
        t_trip: args.t_trip,
        jobs,
    };
    let meter = Meter::new(todo.len());
    run_sweep(&bases, &list, &todo, &cfg, |rec| {
        writer.write(&rec)?;
        meter.tick(&rec);
        Ok(())
    })?;
    meter.finish();
    if parquet_out {
        let all = policy_switch::read_records(&jsonl)
            .with_context(|| format!("reading back {}", jsonl.display()))?;
        crate::results_parquet::write_results(&args.out, &all)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
    }
    progress(
        &format!(
            "done: {}; results in {}",
            meter.summary(),
            args.out.display()
        ),
        t0,
    );
    Ok(Outcome::Success)
}

/// Every load scale × renewable share, each with its Monte-Carlo samples when
/// operating-point noise is on (load scale outermost, then share, then sample).
fn operating_points(args: &SweepArgs) -> anyhow::Result<Vec<OperatingPoint>> {
    let (sigma, n) = (args.op_noise, args.op_samples);
    if !(sigma.is_finite() && sigma >= 0.0) {
        bail!("--op-noise must be a finite σ ≥ 0");
    }
    if (sigma > 0.0) != (n > 0) {
        bail!("--op-noise σ > 0 and --op-samples N ≥ 1 go together");
    }
    let samples: Vec<Option<usize>> = if n > 0 {
        (0..n).map(Some).collect()
    } else {
        vec![None]
    };
    let shares = renewable_shares(&args.engine.renewable_share)?;
    let mut points = Vec::new();
    for load_scale in load_scales(&args.engine.load_scale)? {
        for &renewable_share in &shares {
            for &op_sample in &samples {
                points.push(OperatingPoint {
                    load_scale,
                    op_sample,
                    renewable_share,
                });
            }
        }
    }
    Ok(points)
}

fn stages(args: &SweepArgs) -> anyhow::Result<usize> {
    let d = args.engine.dispatch;
    if !(d.is_finite() && d > 0.0) {
        bail!("--dispatch must be > 0");
    }
    let Some(h) = args.horizon else {
        if args.engine.stages == 0 {
            bail!("--stages must be ≥ 1");
        }
        return Ok(args.engine.stages);
    };
    if !(h.is_finite() && h > 0.0) {
        bail!("--horizon must be > 0 s");
    }
    Ok(((h / d) - 1e-9).ceil().max(1.0) as usize)
}

/// Progress: an indicatif bar on a terminal, plain periodic lines otherwise.
struct Meter {
    bar: Option<ProgressBar>,
    total: usize,
    done: AtomicUsize,
    counts: Mutex<[usize; 6]>,
    start: Instant,
    last_line: Mutex<Instant>,
}

impl Meter {
    fn new(total: usize) -> Self {
        Meter {
            bar: crate::progress::bar(total),
            total,
            done: AtomicUsize::new(0),
            counts: Mutex::new([0; 6]),
            start: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    fn tick(&self, rec: &SweepRecord) {
        let k = match rec.outcome {
            OutcomeType::Stable => 0,
            OutcomeType::Saved => 1,
            OutcomeType::NotSaved => 2,
            OutcomeType::Collapsed => 3,
            OutcomeType::NumericalFailure => 4,
            OutcomeType::PowerFlowFailed => 5,
        };
        if let Ok(mut c) = self.counts.lock() {
            c[k] += 1;
        }
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(bar) = &self.bar {
            bar.set_message(self.summary());
            bar.inc(1);
            return;
        }
        let Ok(mut last) = self.last_line.lock() else {
            return;
        };
        if last.elapsed() >= Duration::from_secs(10) || n == self.total {
            *last = Instant::now();
            let t = self.start.elapsed().as_secs_f64();
            let rate = n as f64 / t.max(1e-9);
            let eta = (self.total - n) as f64 / rate.max(1e-9);
            eprintln!(
                "{n}/{} contingencies, {rate:.1}/s, ETA {eta:.0} s ({})",
                self.total,
                self.summary()
            );
        }
    }

    fn summary(&self) -> String {
        let c = self.counts.lock().map(|c| *c).unwrap_or_default();
        format!(
            "stable {} saved {} not_saved {} collapsed {} failed {} no_power_flow {}",
            c[0], c[1], c[2], c[3], c[4], c[5]
        )
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
