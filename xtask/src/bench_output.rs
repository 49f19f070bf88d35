//! `cargo xtask bench-output`: what writing trajectories and printing power flows costs,
//! measured on whole `gridswitch` processes in one interleaved run (docs/BENCHMARKS.md,
//! "Trajectory output"):
//!
//! - IEEE 39 N-2, 20 s: no output, CSV and Parquet, each on the writer thread and inline
//!   (`--out-inline`), and Parquet with `--out-precision f32`;
//! - with `--large`, ACTIVSg2000 with `synth-dyr` data, 20 s fault, one solver thread: no
//!   output, CSV, Parquet (also inline and at `f32`), and `--channels omega,V:1001-1100 --out-dt 0.05` to Parquet;
//! - with `--pf`, `gridswitch pf case2383wp.m` against PYPOWER's `runpf` on the same case
//!   (when `python3 -c "import pypower"` works).
//!
//! Every figure is the median (and minimum) of wall time and of the child's CPU time
//! (user + system, `getrusage`), with its ratio to the run without output.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{bail, Context};

use crate::runner::{self, median, minimum};

/// Options of `cargo xtask bench-output`.
#[derive(Debug, clap::Args)]
pub struct BenchOutputArgs {
    /// Interleaved repetitions of every IEEE 39 variant.
    #[arg(long, default_value_t = 20)]
    runs: usize,
    /// Also ACTIVSg2000 (about 2 s a run), this many repetitions.
    #[arg(long)]
    large: Option<usize>,
    /// Also `pf case2383wp.m` against PYPOWER, this many repetitions.
    #[arg(long)]
    pf: Option<usize>,
    /// Also append the tables to docs/BENCHMARKS.md.
    #[arg(long)]
    write: bool,
}

/// Wall and CPU seconds of one child process.
#[derive(Debug, Clone, Copy)]
struct Timing {
    wall: f64,
    cpu: f64,
}

/// User + system CPU seconds of every waited-for child so far.
fn children_cpu() -> f64 {
    // SAFETY: `getrusage` writes into the zeroed struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(u.ru_utime) + s(u.ru_stime)
}

fn time(cmd: &mut Command) -> anyhow::Result<Timing> {
    let c0 = children_cpu();
    let t0 = Instant::now();
    let status = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .context("cannot run gridswitch")?;
    let wall = t0.elapsed().as_secs_f64();
    if !status.success() {
        bail!("{cmd:?} failed: {status}");
    }
    Ok(Timing {
        wall,
        cpu: children_cpu() - c0,
    })
}

/// One variant of a measured command: a name, extra arguments, the file it writes.
struct Variant {
    name: &'static str,
    args: Vec<String>,
    file: Option<PathBuf>,
}

fn variant(name: &'static str, file: Option<PathBuf>, extra: &[&str]) -> Variant {
    let mut args = Vec::new();
    if let Some(f) = &file {
        args.push("--out".to_string());
        args.push(f.display().to_string());
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    Variant { name, args, file }
}

/// Runs every variant `runs` times, interleaved, and renders the table.
fn measure(
    exe: &Path,
    scratch: &Path,
    base: &[&str],
    variants: &[Variant],
    runs: usize,
    one_thread: bool,
) -> anyhow::Result<String> {
    let mut res: Vec<Vec<Timing>> = vec![Vec::new(); variants.len()];
    let load0 = runner::machine();
    for _ in 0..runs.max(1) {
        for (k, v) in variants.iter().enumerate() {
            let mut cmd = Command::new(exe);
            cmd.current_dir(runner::repo()).args(base).args(&v.args);
            if one_thread {
                cmd.env("RAYON_NUM_THREADS", "1");
            }
            res[k].push(time(&mut cmd)?);
        }
    }
    let load1 = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let stat = |t: &[Timing], f: fn(&Timing) -> f64| {
        let v: Vec<f64> = t.iter().map(f).collect();
        (median(&v), minimum(&v))
    };
    let (bw, _) = stat(&res[0], |t| t.wall);
    let (bc, _) = stat(&res[0], |t| t.cpu);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{load0}; load average {} at the end. `gridswitch {}` + the variant's options, {} interleaved runs each{}.\n",
        load1.split_whitespace().take(3).collect::<Vec<_>>().join(" "),
        base.join(" ")
            .replace(&format!("{}/", scratch.display()), ""),
        runs.max(1),
        if one_thread { ", `RAYON_NUM_THREADS=1`" } else { "" }
    );
    t.push_str(
        "| variant | options | wall median (min) | ratio | CPU median (min) | ratio | file |\n",
    );
    t.push_str("|---|---|---|---|---|---|---|\n");
    for (v, r) in variants.iter().zip(&res) {
        let (w, wmin) = stat(r, |t| t.wall);
        let (c, cmin) = stat(r, |t| t.cpu);
        let size = v
            .file
            .as_ref()
            .and_then(|f| std::fs::metadata(f).ok())
            .map_or("–".to_string(), |m| {
                format!("{:.1} MB", m.len() as f64 / 1e6)
            });
        let _ = writeln!(
            t,
            "| {} | `{}` | {:.1} ms ({:.1}) | {:.2} | {:.1} ms ({:.1}) | {:.2} | {size} |",
            v.name,
            v.args
                .join(" ")
                .replace(&format!("{}/", scratch.display()), ""),
            w * 1e3,
            wmin * 1e3,
            w / bw,
            c * 1e3,
            cmin * 1e3,
            c / bc
        );
    }
    Ok(t)
}

/// Python that parses case2383wp for PYPOWER (then `solve(ppc)` runs `runpf`).
const PYPOWER_SETUP: &str = "import sys, time\n\
     sys.path.insert(0, 'grid-model/tests/data/pf')\n\
     from make_pypower_refs import parse_m, solve\n\
     ppc = parse_m('cases/matpower/case2383wp.m')\n";

/// One timed `runpf`, printed in seconds.
const PYPOWER_SOLVE: &str =
    "t = time.perf_counter(); solve(ppc); print(time.perf_counter() - t, flush=True)";

/// PYPOWER's `runpf` on case2383wp, timed inside Python (parse excluded), `runs` times.
fn pypower(runs: usize) -> anyhow::Result<Vec<f64>> {
    let script = format!("{PYPOWER_SETUP}for _ in range({runs}):\n    {PYPOWER_SOLVE}\n");
    let out = Command::new("python3")
        .current_dir(runner::repo())
        .args(["-c", &script])
        .output()
        .context("cannot run python3")?;
    if !out.status.success() {
        bail!("PYPOWER: {}", String::from_utf8_lossy(&out.stderr));
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.trim().parse::<f64>().context("PYPOWER timing"))
        .collect()
}

/// Our `pf` process and PYPOWER's `runpf` in turn, `runs` rounds: one Python process
/// solves the parsed case each time it reads a line, between two of our runs, so both
/// are timed in the same machine state. Returns (ours, PYPOWER) wall times, s.
fn paired(exe: &Path, base: &[&str], runs: usize) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    use std::io::{BufRead, BufReader, Write};
    let script = format!(
        "{PYPOWER_SETUP}print('ready', flush=True)\nfor _ in sys.stdin:\n    {PYPOWER_SOLVE}\n"
    );
    let mut py = Command::new("python3")
        .current_dir(runner::repo())
        .args(["-W", "ignore", "-c", &script])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .context("cannot run python3")?;
    let (Some(mut to_py), Some(from_py)) = (py.stdin.take(), py.stdout.take()) else {
        bail!("PYPOWER: no pipes");
    };
    let mut lines = BufReader::new(from_py).lines();
    let mut next = || -> anyhow::Result<String> {
        lines
            .next()
            .context("PYPOWER stopped")?
            .context("PYPOWER output")
    };
    if next()? != "ready" {
        bail!("PYPOWER did not start");
    }
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let mut cmd = Command::new(exe);
        cmd.current_dir(runner::repo()).args(base);
        ours.push(time(&mut cmd)?.wall);
        writeln!(to_py)?;
        theirs.push(next()?.trim().parse::<f64>().context("PYPOWER timing")?);
    }
    drop(to_py);
    py.wait()?;
    Ok((ours, theirs))
}

/// "median M ms (min m)" of a sample in seconds.
fn median_min(v: &[f64]) -> String {
    format!(
        "median {:.1} ms (min {:.1})",
        median(v) * 1e3,
        minimum(v) * 1e3
    )
}

/// The first line of an error and its causes, for a line of the report.
fn first_line(e: &anyhow::Error) -> String {
    format!("{e:#}").lines().next().unwrap_or("").to_string()
}

/// Runs the measurements; returns whether every run succeeded.
pub fn run(args: &BenchOutputArgs) -> anyhow::Result<bool> {
    let exe = runner::build_gridswitch()?;
    let scratch = runner::scratch_dir("bench-output")?;
    let mut doc = format!("### `cargo xtask bench-output`, {}\n\n", runner::today());
    let ieee39 = [
        "simulate",
        "cases/ieee39/ieee39.raw",
        "--dyr",
        "cases/ieee39/ieee39_ref.dyr",
        "--event",
        "trip:19-20:1",
        "--event",
        "trip:2-25:1",
        "--tf",
        "20",
    ];
    let (csv, pq) = (scratch.join("r.csv"), scratch.join("r.parquet"));
    let pq32 = scratch.join("r32.parquet");
    let variants = [
        variant("none", None, &[]),
        variant("CSV, writer thread", Some(csv.clone()), &[]),
        variant("CSV, inline", Some(csv.clone()), &["--out-inline"]),
        variant("Parquet, writer thread", Some(pq.clone()), &[]),
        variant("Parquet, inline", Some(pq.clone()), &["--out-inline"]),
        variant(
            "Parquet, f32",
            Some(pq32.clone()),
            &["--out-precision", "f32"],
        ),
    ];
    eprintln!("IEEE 39 N-2 ...");
    doc.push_str("IEEE 39 N-2, 20 s. ");
    doc.push_str(&measure(
        &exe, &scratch, &ieee39, &variants, args.runs, false,
    )?);
    if let Some(runs) = args.large {
        let dyr = scratch.join("2k.dyr");
        let st = Command::new(&exe)
            .current_dir(runner::repo())
            .args(["synth-dyr", "cases/matpower/case_ACTIVSg2000.m", "--out"])
            .arg(&dyr)
            .stderr(Stdio::null())
            .status()?;
        if !st.success() {
            bail!("synth-dyr failed");
        }
        let dyr_s = dyr.display().to_string();
        let base = [
            "simulate",
            "cases/matpower/case_ACTIVSg2000.m",
            "--dyr",
            &dyr_s,
            "--event",
            "fault:7346:1.0:1.1",
            "--tf",
            "20",
        ];
        let thin = scratch.join("thin.parquet");
        let variants = [
            variant("none", None, &[]),
            variant("CSV", Some(csv.clone()), &[]),
            variant("Parquet", Some(pq.clone()), &[]),
            variant("Parquet, inline", Some(pq.clone()), &["--out-inline"]),
            variant(
                "Parquet, f32",
                Some(pq32.clone()),
                &["--out-precision", "f32"],
            ),
            variant(
                "Parquet, ω + 100 V at 0.05 s",
                Some(thin),
                &["--channels", "omega,V:1001-1100", "--out-dt", "0.05"],
            ),
        ];
        eprintln!("ACTIVSg2000 ...");
        doc.push_str("\nACTIVSg2000 (synth-dyr), 20 s fault. ");
        doc.push_str(&measure(&exe, &scratch, &base, &variants, runs, true)?);
    }
    if let Some(runs) = args.pf {
        eprintln!("pf case2383wp ...");
        let base = ["pf", "cases/matpower/case2383wp.m"];
        let mut ours = Vec::new();
        for _ in 0..runs.max(1) {
            let mut cmd = Command::new(&exe);
            cmd.current_dir(runner::repo()).args(base);
            ours.push(time(&mut cmd)?);
        }
        let w: Vec<f64> = ours.iter().map(|t| t.wall).collect();
        let c: Vec<f64> = ours.iter().map(|t| t.cpu).collect();
        let _ = write!(
            doc,
            "\n`gridswitch pf cases/matpower/case2383wp.m` (whole process, {} runs; {}): wall median {:.1} ms (min {:.1}), CPU median {:.1} ms",
            runs.max(1),
            runner::machine(),
            median(&w) * 1e3,
            minimum(&w) * 1e3,
            median(&c) * 1e3
        );
        let alone = match pypower(runs.max(1)) {
            Ok(p) => format!(
                "; PYPOWER `runpf` alone (parsed case, same run): {} — {:.1}× our whole process (medians).",
                median_min(&p),
                median(&p) / median(&w)
            ),
            Err(e) => format!("; PYPOWER not run: {}", first_line(&e)),
        };
        let in_turn = match paired(&exe, &base, runs.max(1)) {
            Ok((w, p)) => format!(
                "The same, paired ({} rounds of one `pf` process then one PYPOWER `runpf`): ours {}, PYPOWER {} — {:.1}× (medians).",
                w.len(),
                median_min(&w),
                median_min(&p),
                median(&p) / median(&w)
            ),
            Err(e) => format!("Paired PYPOWER not run: {}", first_line(&e)),
        };
        let _ = writeln!(doc, "{alone}\n\n{in_turn}");
    }
    std::fs::remove_dir_all(&scratch).ok();
    print!("{doc}");
    if args.write {
        let path = runner::repo().join("docs/BENCHMARKS.md");
        let mut text = std::fs::read_to_string(&path).unwrap_or_default();
        text.push('\n');
        text.push_str(&doc);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("appended to {}", path.display());
    }
    Ok(true)
}
