//! `gridswitch pf`: AC power flow of a case file or the embedded IEEE 39-bus case.

use std::path::Path;

use std::io::Write as _;

use anyhow::Context;
use grid_model::io::matpower::parse_matpower;
use grid_model::io::read_case;
use grid_model::powerflow::{solution_branch_flows, solve_ac, PfOptions, PowerFlowSolution};
use grid_model::{Case, GridError};
use serde::Serialize;

use super::Outcome;
use crate::args::{Format, PfArgs};

/// MATPOWER case39 (New England 39-bus), embedded so `gridswitch pf` works anywhere.
const CASE39: &str = include_str!("../../../cases/matpower/case39.m");

/// Heap a power flow needs per byte of its MATPOWER file, with a margin: the heap grows by
/// 8.0–10.3 bytes per byte (case300 8.3, case2383wp 10.3 (3.5 MB for 341 kB),
/// case_ACTIVSg2000 8.6, case_ACTIVSg10k 8.0).
const HEAP_PER_CASE_BYTE: usize = 11;

/// The most heap faulted in ahead of the power flow (below the mmap threshold set here,
/// so the block comes from the heap).
const MAX_PREFAULT: usize = 24 << 20;

/// A transparent huge page, bytes.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const HUGE: usize = 2 << 20;

/// Prepares glibc's heap for one power flow of a case of `case_bytes` bytes:
/// - keeps the large short-lived buffers (the parser's cells, the factors) on the heap,
///   where later allocations reuse their pages, instead of fresh mappings that are
///   faulted in page by page and unmapped on free (about 400 fewer page faults of 1600
///   on case2383wp);
/// - starts the power flow's part of the heap on a 2 MB boundary ([`align_heap_top`]),
///   grows it once by the size the power flow is expected to need, in whole transparent
///   huge pages, and faults it in ahead of use ([`populate`]).
///
/// Only this one-shot command sets it. Where glibc lays the heap out otherwise than
/// expected, the hints land beside the power flow's memory: it then faults in as usual.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn prepare_heap(case_bytes: usize) {
    let want = case_bytes
        .saturating_mul(HEAP_PER_CASE_BYTE)
        .min(MAX_PREFAULT);
    let huge = huge_pages_on();
    // SAFETY: `mallopt` only sets allocator parameters (a rejected value leaves the
    // defaults); the helpers only allocate, free and read the program break, and need
    // (their `# Safety`) that no other thread allocates: none has started yet.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
        if want == 0 {
            return;
        }
        let Some(start) = align_heap_top() else {
            return;
        };
        // Whole huge pages from the boundary on. The block reaches a little past them so
        // that the free top's header, written at its end, lies outside: a huge page cannot
        // back a 2 MB block with a 4 kB page already in it.
        let bytes = want.next_multiple_of(HUGE);
        if let Some(brk) = grow_heap(bytes + 64) {
            populate(start, (start + bytes).min(brk), huge);
        }
    }
}

/// Where the next block served by the heap's free top would start: that chunk's 16-byte
/// header sits at the top's start, the program break less the top's size (glibc's main
/// arena, contiguous).
///
/// # Safety
/// Only while nothing else allocates.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
unsafe fn heap_top() -> Option<usize> {
    // `mallinfo` (not `mallinfo2`, glibc 2.33) keeps the binary to older glibc; the top
    // is far below its `int` limit here.
    let top_size = usize::try_from(libc::mallinfo().keepcost).ok()?;
    Some((libc::sbrk(0) as usize).checked_sub(top_size)? + 16)
}

/// Moves the start of the heap's free top to a 2 MB boundary, so that what the power flow
/// allocates lies in whole transparent huge pages: the bytes below the boundary go to a
/// block that is never freed nor written (address space only). Returns where the free
/// top then starts (the boundary, unless glibc placed the block elsewhere).
///
/// # Safety
/// Only while nothing else allocates.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
unsafe fn align_heap_top() -> Option<usize> {
    let top = heap_top()?;
    let mut boundary = top.next_multiple_of(HUGE);
    // A block this large comes from the top, not from a freed chunk.
    if boundary - top < MIN_PAD {
        boundary += HUGE;
    }
    // A block of n bytes takes n + 8 rounded up to 16 from its header on, so the next
    // block's bytes start `boundary - top` after this one's.
    // `black_box`: an allocation only tested for null is otherwise optimised away.
    if std::hint::black_box(libc::malloc(boundary - top - 8)).is_null() {
        return Some(top);
    }
    heap_top()
}

/// The smallest block left below the boundary by [`align_heap_top`].
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MIN_PAD: usize = 256 << 10;

/// Grows the heap to hold a block of `bytes` (allocated and freed); the new program break.
///
/// # Safety
/// Only while nothing else allocates (another thread could take the block's memory).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
unsafe fn grow_heap(bytes: usize) -> Option<usize> {
    // `black_box`: a malloc/free pair without a use is otherwise optimised away.
    let block = std::hint::black_box(libc::malloc(bytes));
    if block.is_null() {
        return None;
    }
    libc::free(block);
    Some(libc::sbrk(0) as usize)
}

/// Whether the kernel backs `MADV_HUGEPAGE` memory with transparent huge pages
/// (`enabled` is `[always]` or `[madvise]`). Read into a stack buffer: nothing is
/// allocated.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn huge_pages_on() -> bool {
    use std::io::Read as _;
    let mut buf = [0u8; 64];
    let Ok(mut f) = std::fs::File::open("/sys/kernel/mm/transparent_hugepage/enabled") else {
        return false;
    };
    let n = f.read(&mut buf).unwrap_or(0);
    let text = &buf[..n];
    [&b"[always]"[..], b"[madvise]"]
        .iter()
        .any(|on| text.windows(on.len()).any(|w| w == *on))
}

/// Faults in the heap between `start` and `end` (free memory of the heap's own mapping)
/// with one `madvise(MADV_POPULATE_WRITE)` instead of one page fault per page. The 2 MB
/// blocks wholly inside are asked for as transparent huge pages (`MADV_HUGEPAGE`): 4 MB
/// then take ≈ 0.1 ms to fault in and 0.03 ms to unmap at exit, against 1.5 and 0.4 ms in
/// 4 kB pages (this VM). With `huge` pages on, the call is made here: a thread would make
/// every later `malloc` take glibc's arena lock (≈ 0.2 ms of the power flow's). Without,
/// it runs on a thread of its own, beside the parse (a page the power flow reaches first
/// just faults in as before). A kernel without these calls (before 5.14) refuses them;
/// pages then fault in on first use.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn populate(start: usize, end: usize, huge: bool) {
    let from = start.next_multiple_of(4096);
    let (huge_from, huge_to) = (start.next_multiple_of(HUGE), end / HUGE * HUGE);
    // SAFETY: both calls only change how pages of this range are backed and faulted
    // in, never their contents, so they are safe beside the allocator's use of them.
    unsafe {
        if huge_to > huge_from {
            libc::madvise(
                huge_from as *mut libc::c_void,
                huge_to - huge_from,
                libc::MADV_HUGEPAGE,
            );
        }
    }
    if end <= from {
        return;
    }
    // SAFETY: as above.
    let fault_in = move || unsafe {
        libc::madvise(
            from as *mut libc::c_void,
            end - from,
            libc::MADV_POPULATE_WRITE,
        )
    };
    if huge || std::thread::Builder::new().spawn(fault_in).is_err() {
        fault_in();
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn prepare_heap(_case_bytes: usize) {}

/// Runs the subcommand.
pub fn run(args: &PfArgs) -> anyhow::Result<Outcome> {
    let case_bytes = args
        .case
        .as_ref()
        .and_then(|p| std::fs::metadata(p).ok())
        .map_or(CASE39.len(), |m| {
            usize::try_from(m.len()).unwrap_or(usize::MAX)
        });
    prepare_heap(case_bytes);
    let case = match &args.case {
        Some(path) => {
            read_case(path).with_context(|| format!("cannot read case {}", path.display()))?
        }
        None => {
            parse_matpower(CASE39, Path::new("case39.m (embedded)")).context("embedded case39")?
        }
    };
    for w in &case.warnings {
        eprintln!("warning: {w}");
    }
    let opts = PfOptions {
        flat_start: args.flat_start,
        enforce_q_limits: args.enforce_q_limits,
        q_limit_recovery: args.q_limit_recovery,
        ..Default::default()
    };
    match solve_ac(&case, &opts) {
        Ok(sol) => {
            match args.format {
                Format::Text => print_text(&case, &sol),
                Format::Json => {
                    // Only the JSON report lists branch flows (a second Ybus build).
                    let flows = solution_branch_flows(&case, &sol)?;
                    print_json(&json_report(&case, &sol, &flows))?
                }
            }
            // A one-shot command: the process's exit frees the case at once (its drop is
            // some 0.9 M instructions of small frees on case2383wp).
            std::mem::forget(case);
            Ok(Outcome::Success)
        }
        Err(
            e @ GridError::PowerFlowDiverged {
                iterations,
                max_mismatch,
                ..
            },
        ) => {
            if args.format == Format::Json {
                print_json(&JsonReport {
                    converged: false,
                    iterations,
                    max_mismatch_pu: max_mismatch,
                    buses: Vec::new(),
                    branches: Vec::new(),
                })?;
            }
            eprintln!("error: {}: {e}", case.name);
            Ok(Outcome::NotConverged)
        }
        Err(e) => Err(e).with_context(|| format!("power flow of {}", case.name)),
    }
}

#[derive(Serialize)]
struct JsonBus {
    bus: u32,
    vm: f64,
    va_deg: f64,
}

#[derive(Serialize)]
struct JsonBranch {
    from: u32,
    to: u32,
    ckt: String,
    p_from_mw: f64,
    q_from_mvar: f64,
    p_to_mw: f64,
    q_to_mvar: f64,
}

#[derive(Serialize)]
struct JsonReport {
    converged: bool,
    iterations: usize,
    max_mismatch_pu: f64,
    buses: Vec<JsonBus>,
    branches: Vec<JsonBranch>,
}

fn json_report(
    case: &Case,
    sol: &PowerFlowSolution,
    flows: &[grid_model::network::BranchFlow],
) -> JsonReport {
    let base = case.base_mva;
    JsonReport {
        converged: sol.converged,
        iterations: sol.iterations,
        max_mismatch_pu: sol.max_mismatch_pu,
        buses: case
            .buses
            .iter()
            .enumerate()
            .map(|(b, bus)| JsonBus {
                bus: bus.number,
                vm: sol.vm[b],
                va_deg: sol.va[b].to_degrees(),
            })
            .collect(),
        branches: case
            .branches
            .iter()
            .zip(flows)
            .map(|(br, f)| JsonBranch {
                from: case.buses[br.from].number,
                to: case.buses[br.to].number,
                ckt: br.ckt.clone(),
                p_from_mw: f.s_from.re * base,
                q_from_mvar: f.s_from.im * base,
                p_to_mw: f.s_to.re * base,
                q_to_mvar: f.s_to.im * base,
            })
            .collect(),
    }
}

fn print_json(report: &JsonReport) -> anyhow::Result<()> {
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    serde_json::to_writer_pretty(&mut out, report).context("serialising the JSON report")?;
    out.write_all(b"\n")?;
    out.flush().context("writing the JSON report")?;
    Ok(())
}

/// Appends `v` with `decimals` decimals (≤ 6), right-aligned in `width`, exactly as
/// `format!("{v:>width$.decimals$}")` does, without the exact-decimal machinery of `fmt`
/// except near a rounding tie, where it defers to it.
fn push_fixed(out: &mut String, v: f64, width: usize, decimals: u32) {
    use std::fmt::Write as _;
    let scale = 10f64.powi(decimals as i32);
    let m = v.abs() * scale;
    // Below 1e15 the integer part is exact as u64: no libm trunc/round (larger, NaN and
    // infinite values go to `fmt` below).
    let int = if m < 1e15 { m as u64 } else { 0 };
    let frac = m - int as f64;
    // The product's rounding error is below 1 ulp of m; stay clear of the tie by 4.
    let near_tie = (frac - 0.5).abs() <= 4.0 * m * f64::EPSILON;
    if !v.is_finite() || m >= 1e15 || near_tie {
        let _ = write!(out, "{v:>width$.prec$}", prec = decimals as usize);
        return;
    }
    // Rounded half away from zero, as `f64::round` (a tie went to `fmt` above).
    let mut digits = int + u64::from(frac >= 0.5);
    let mut buf = [0u8; 32];
    let mut k = buf.len();
    for d in 0..decimals.max(1) + 20 {
        if d == decimals && decimals > 0 {
            k -= 1;
            buf[k] = b'.';
        }
        k -= 1;
        buf[k] = b'0' + (digits % 10) as u8;
        digits /= 10;
        if digits == 0 && d >= decimals {
            break;
        }
    }
    if v.is_sign_negative() {
        k -= 1;
        buf[k] = b'-';
    }
    let text = &buf[k..];
    for _ in text.len()..width {
        out.push(' ');
    }
    push_ascii(out, text);
}

/// Appends ASCII bytes (digits, sign, point): a predictable test per byte instead of a
/// UTF-8 validation per number.
fn push_ascii(out: &mut String, text: &[u8]) {
    out.extend(text.iter().map(|&b| char::from(b)));
}

/// Appends `v` right-aligned in `width` (integers).
fn push_right(out: &mut String, mut v: u32, width: usize) {
    let mut buf = [0u8; 10];
    let mut k = buf.len();
    loop {
        k -= 1;
        buf[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for _ in buf.len() - k..width {
        out.push(' ');
    }
    push_ascii(out, &buf[k..]);
}

fn print_text(case: &Case, sol: &PowerFlowSolution) {
    let base = case.base_mva;
    let mut out = String::with_capacity(64 * (case.buses.len() + 4));
    out.push_str(&format!(
        "Power flow: {} ({} buses, {} branches)\n",
        case.name,
        case.buses.len(),
        case.branches.len()
    ));
    out.push_str(&format!(
        "{:>8}  {:<12} {:>8} {:>10}\n",
        "bus", "name", "Vm (pu)", "Va (deg)"
    ));
    for (b, bus) in case.buses.iter().enumerate() {
        push_right(&mut out, bus.number, 8);
        out.push_str("  ");
        out.push_str(&bus.name);
        for _ in bus.name.chars().count()..12 {
            out.push(' ');
        }
        out.push(' ');
        push_fixed(&mut out, sol.vm[b], 8, 4);
        out.push(' ');
        push_fixed(&mut out, sol.va[b].to_degrees(), 10, 4);
        out.push('\n');
    }
    let pg: f64 = sol.pg.iter().sum::<f64>() * base;
    let qg: f64 = sol.qg.iter().sum::<f64>() * base;
    let (mut pd, mut qd) = (0.0, 0.0);
    for l in case.loads.iter().filter(|l| l.in_service) {
        pd += l.p_at(sol.vm[l.bus]) * base;
        qd += l.q_at(sol.vm[l.bus]) * base;
    }
    out.push_str(&format!(
        "converged in {} iterations, max mismatch {:.2e} pu; generation {pg:.2} MW {qg:.2} MVAr; load {pd:.2} MW {qd:.2} MVAr\n",
        sol.iterations, sol.max_mismatch_pu
    ));
    // One write; a closed pipe (`| head`) is not an error of the power flow.
    let _ = std::io::stdout().lock().write_all(out.as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formatting_matches_fmt() {
        let mut vals = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            1.00005,
            1.00015,
            0.99995,
            -0.00004,
            -0.00005,
            123.45675,
            1e-9,
            -1e-9,
            9.99995,
            99999.99995,
            1e14,
            1e16,
            0.1,
            0.2,
            0.3,
            -179.99999,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ];
        let mut x: u64 = 0x243F6A8885A308D3;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            vals.push((u - 0.5) * 400.0);
            vals.push(0.9 + 0.2 * u);
            // Exact ties at 4 and 2 decimals.
            vals.push(((x % 2_000_000) as f64 + 0.5) / 1e4);
            vals.push(((x % 20_000) as f64 - 10_000.5) / 100.0);
        }
        for &v in &vals {
            for (w, d) in [(8, 4), (10, 4), (0, 2), (12, 6)] {
                let mut s = String::new();
                push_fixed(&mut s, v, w, d);
                assert_eq!(s, format!("{v:>w$.d$}", d = d as usize), "{v:e} at {w}.{d}");
            }
        }
        let mut s = String::new();
        push_right(&mut s, 39, 8);
        assert_eq!(s, format!("{:>8}", 39));
    }
}
