//! `cargo xtask report-check`: builds the reproduce report, opens its `report.html` in
//! headless Chromium (Debian's `chromium`, installed with apt-get when missing), saves a
//! screenshot, and fails on a console message or on an image that did not load.

use std::path::PathBuf;
use std::process::Command;

use anyhow::{bail, Context};

use crate::runner;

/// Options of `cargo xtask report-check`.
#[derive(Debug, clap::Args)]
pub struct ReportCheckArgs {
    /// Use this `gridswitch` binary instead of building the release one.
    #[arg(long)]
    exe: Option<PathBuf>,
    /// Directory of the report and the screenshot (default: a scratch directory).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Width of the browser window, px (the screenshot is this wide).
    #[arg(long, default_value_t = 1280)]
    width: u32,
    /// Height of the screenshot, px.
    #[arg(long, default_value_t = 3000)]
    height: u32,
}

/// Runs the check; returns whether the page passed.
pub fn run(a: &ReportCheckArgs) -> anyhow::Result<bool> {
    let exe = match &a.exe {
        Some(p) => p.clone(),
        None => runner::build_gridswitch()?,
    };
    let out = match &a.out {
        Some(p) => p.clone(),
        None => runner::scratch_dir("report-check")?,
    };
    let report = out.join("report");
    let status = Command::new(&exe)
        .arg("reproduce")
        .arg("--out")
        .arg(&report)
        .status()
        .with_context(|| format!("running {}", exe.display()))?;
    if !status.success() {
        bail!("gridswitch reproduce failed ({status})");
    }
    let html = std::fs::canonicalize(report.join("report.html")).context("report.html")?;
    let text = std::fs::read_to_string(&html)?;
    let expected = text.matches("<img ").count() + text.matches("<svg ").count();
    let browser = chromium()?;
    let url = format!("file://{}", html.display());
    let shot = out.join("report-screenshot.png");
    let base = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
        "--allow-file-access-from-files",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=10000",
    ];
    let window = format!("--window-size={},{}", a.width, a.height);
    let shot_run = Command::new(&browser)
        .args(base)
        .arg(&window)
        .arg(format!("--screenshot={}", shot.display()))
        .arg(&url)
        .output()
        .context("running chromium for the screenshot")?;
    let dom_run = Command::new(&browser)
        .args(base)
        .arg(&window)
        .arg("--dump-dom")
        .arg(&url)
        .output()
        .context("running chromium for the DOM")?;
    let mut problems = Vec::new();
    for run in [&shot_run, &dom_run] {
        let log = String::from_utf8_lossy(&run.stderr);
        problems.extend(
            log.lines()
                .filter(|l| l.contains(":CONSOLE"))
                .map(|l| format!("console: {l}")),
        );
    }
    if !shot.is_file() {
        problems.push(format!(
            "no screenshot written ({}): {}",
            shot_run.status,
            String::from_utf8_lossy(&shot_run.stderr).trim()
        ));
    }
    let dom = String::from_utf8_lossy(&dom_run.stdout);
    let attr = |name: &str| -> Option<String> {
        let key = format!("{name}=\"");
        let start = dom.find(&key)? + key.len();
        dom[start..].split('"').next().map(str::to_string)
    };
    match attr("data-images").as_deref() {
        Some("ok") => {}
        Some(v) => problems.push(format!("images: {v}")),
        None => problems.push("the page's image check did not run (no data-images)".into()),
    }
    let counted: Option<usize> = attr("data-image-count").and_then(|c| c.parse().ok());
    if counted != Some(expected) {
        problems.push(format!(
            "the page shows {counted:?} images, report.html holds {expected}"
        ));
    }
    println!("report: {}", html.display());
    println!("screenshot: {}", shot.display());
    println!("images: {expected} (inline SVG and PNG data URIs)");
    if problems.is_empty() {
        println!("report-check: PASS");
        Ok(true)
    } else {
        for p in &problems {
            println!("FAIL {p}");
        }
        println!("report-check: FAIL ({} problems)", problems.len());
        Ok(false)
    }
}

/// Debian's `chromium`, installed with apt-get when it is missing.
fn chromium() -> anyhow::Result<PathBuf> {
    let find = || {
        ["chromium", "chromium-browser"].iter().find_map(|name| {
            std::env::var_os("PATH").and_then(|paths| {
                std::env::split_paths(&paths)
                    .map(|d| d.join(name))
                    .find(|p| p.is_file())
            })
        })
    };
    if let Some(p) = find() {
        return Ok(p);
    }
    eprintln!("chromium is missing: installing Debian's package with apt-get");
    for args in [&["update"][..], &["install", "-y", "chromium"][..]] {
        let ok = Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            bail!(
                "apt-get {} failed: install chromium by hand",
                args.join(" ")
            );
        }
    }
    find().ok_or_else(|| anyhow::anyhow!("chromium is still not on PATH after apt-get"))
}
