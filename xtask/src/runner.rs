//! Building and running the release `gridswitch` binary and the ANDES tool.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context};

use crate::scenarios::{Scenario, STEP};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Builds the release `gridswitch` binary (respecting `CARGO_TARGET_DIR`) and returns its path.
pub fn build_gridswitch() -> anyhow::Result<PathBuf> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(repo())
        .args(["build", "--release", "-p", "cli", "--message-format=json"])
        .stderr(std::process::Stdio::inherit())
        .output()
        .context("cannot run cargo build")?;
    if !out.status.success() {
        bail!("cargo build --release -p cli failed");
    }
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        if msg["reason"] == "compiler-artifact" && msg["target"]["name"] == "gridswitch" {
            if let Some(exe) = msg["executable"].as_str() {
                return Ok(PathBuf::from(exe));
            }
        }
    }
    bail!("cargo did not report the gridswitch executable")
}

/// What one `gridswitch simulate` run reported in its `--summary`, plus the process time.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// `completed` or `collapsed`.
    pub outcome: String,
    /// Time-domain run (stepping and recording), s.
    pub wall: f64,
    /// Parsing, power flow, build and initialisation, s.
    pub build: f64,
    /// The whole process, s.
    pub process: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Newton iterations.
    pub newton: u64,
    /// Jacobian evaluations.
    pub jacobians: u64,
    /// Numeric factorisations.
    pub factorizations: u64,
}

/// Runs `gridswitch simulate` on `s` with the ANDES swing form; `csv` receives the
/// trajectory if given. `scratch` is a directory for the summary file.
pub fn simulate(
    exe: &Path,
    s: &Scenario,
    csv: Option<&Path>,
    scratch: &Path,
) -> anyhow::Result<RunSummary> {
    let summary = scratch.join("summary.json");
    let root = repo();
    let mut cmd = Command::new(exe);
    cmd.current_dir(&root)
        .arg("simulate")
        .arg(s.raw)
        .args(["--dyr", s.dyr, "--swing", "torque", "--step", "1/120"])
        .args(["--tf", &s.tf.to_string()])
        .arg("--summary")
        .arg(&summary);
    for e in s.events {
        cmd.args(["--event", e]);
    }
    if let Some(p) = csv {
        cmd.arg("--out").arg(p);
    }
    let t0 = Instant::now();
    let out = cmd
        .output()
        .with_context(|| format!("cannot run {}", exe.display()))?;
    let process = t0.elapsed().as_secs_f64();
    // Exit code 1 is a reported collapse; anything else without a summary is an error.
    let text = std::fs::read_to_string(&summary).with_context(|| {
        format!(
            "{}: no summary (exit {:?}): {}",
            s.name,
            out.status.code(),
            String::from_utf8_lossy(&out.stderr)
        )
    })?;
    std::fs::remove_file(&summary).ok();
    let v: serde_json::Value = serde_json::from_str(&text).context("summary JSON")?;
    let num = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let int = |k: &str| v[k].as_u64().unwrap_or(0);
    Ok(RunSummary {
        outcome: v["outcome"].as_str().unwrap_or("?").to_string(),
        wall: num("wall_seconds"),
        build: num("build_seconds"),
        process,
        steps: int("steps"),
        newton: int("newton_iterations"),
        jacobians: int("jacobian_evaluations"),
        factorizations: int("factorizations"),
    })
}

/// Whether `python3 -c "import andes"` works.
pub fn andes_available() -> bool {
    Command::new("python3")
        .args(["-c", "import andes"])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// One ANDES run: its own time-domain wall time and the whole process's.
#[derive(Debug, Clone, Copy)]
pub struct AndesTiming {
    /// `TDS.run()` wall time as `tools/andes_reference.py` prints it, s.
    pub tds: f64,
    /// The whole process (import, parse, power flow, TDS, CSV), s.
    pub process: f64,
}

/// Runs `tools/andes_reference.py` on `s` (Newton tolerance 1e-8, as the references).
pub fn andes(s: &Scenario, scratch: &Path) -> anyhow::Result<AndesTiming> {
    let out_csv = scratch.join("andes.csv");
    let t0 = Instant::now();
    let out = Command::new("python3")
        .current_dir(repo())
        .arg("tools/andes_reference.py")
        .args([
            s.raw,
            s.dyr,
            s.andes,
            &s.tf.to_string(),
            &format!("{STEP:.18}"),
        ])
        .arg(&out_csv)
        .arg("1e-8")
        .output()
        .context("cannot run python3")?;
    let process = t0.elapsed().as_secs_f64();
    std::fs::remove_file(&out_csv).ok();
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!(
            "ANDES failed on {}: {}{}",
            s.name,
            stdout.trim(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let tds = stdout
        .split("ANDES TDS wall ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .with_context(|| format!("no TDS wall time in ANDES output `{}`", stdout.trim()))?;
    Ok(AndesTiming { tds, process })
}

/// A fresh scratch directory under the system temporary directory.
pub fn scratch_dir(tag: &str) -> anyhow::Result<PathBuf> {
    let dir = std::env::temp_dir().join(format!("gridswitch-xtask-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    Ok(dir)
}

/// Median of a non-empty sample (NaN when empty).
pub fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// Smallest value of a sample (+∞ when empty).
pub fn minimum(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// One line describing the machine: CPU model, cores, load average.
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|t| t.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "?".into());
    format!("{cpu}, {cores} cores, load average {load} at the start")
}

/// Today's date (UTC) as `YYYY-MM-DD`.
pub fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}
