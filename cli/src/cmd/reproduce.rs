//! `gridswitch reproduce` (the paper's Tables 1 and 2 on the embedded IEEE 39, at the
//! nominal and at a stressed operating point) and `gridswitch switch` (the same engine on
//! any case and contingency).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use grid_model::dynamics::event::EventSpec;
use grid_model::dynamics::trajectory::Trajectory;
use grid_model::io::dyr::{parse_dyr, read_dyr, DynamicData};
use grid_model::io::psse_raw::parse_raw;
use grid_model::io::read_case;
use grid_model::network::Layout;
use grid_model::Case;
use policy_switch::{
    replay, replay_states, rollout, run_experiments, MdpState, NetworkState, OperatingPoint,
    Report, SwitchConfig, ValueKind, World,
};

use super::Outcome;
use crate::args::{EngineArgs, ReproduceArgs, SwitchArgs};
use crate::engine::{progress, single_load_scale, single_renewable_share, Common, OpNoise};
use crate::netdraw::{self, Diagram};
use crate::plot::{save, Panel, TrajectoryFigure};
use crate::progress::Progress;

/// Table 2 sequences drawn one picture each at most (`switch` with a large policy set
/// draws none).
const SEQUENCE_PICTURES: usize = 16;

/// The paper's IEEE 39 data (GENROU + IEEET1 + IEEEG2), embedded.
const PAPER_RAW: &str = include_str!("../../../cases/ieee39/ieee39_paper.raw");
const PAPER_DYR: &str = include_str!("../../../cases/ieee39/ieee39_paper.dyr");
/// The paper's N-2 contingency.
const PAPER_N2: [&str; 2] = ["trip:19-20:1.0", "trip:2-25:1.0"];
/// The stressed point is searched on this grid of load scales (hundredths).
const STRESS_GRID: std::ops::RangeInclusive<u32> = 100..=130;

/// One operating point of a run: its name, load scale and report (`None` when the band
/// holds after the contingency and nothing is needed).
struct Scenario {
    name: &'static str,
    load_scale: f64,
    world: World,
    s0: Option<MdpState>,
    report: Option<Report>,
}

/// Runs `gridswitch reproduce`.
pub fn run_reproduce(args: &ReproduceArgs) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let case = parse_raw(PAPER_RAW, Path::new("ieee39_paper.raw (embedded)"))?;
    let dyn_data = parse_dyr(PAPER_DYR, Path::new("ieee39_paper.dyr (embedded)"), &case)?;
    let contingency: Vec<EventSpec> = PAPER_N2
        .iter()
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let subsets = vec![vec![0], vec![1], vec![0, 1]];
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("gridswitch-report"));
    let common = Common::new(&case, "I,LS", &args.engine, t0)?;
    let cfg = switch_config(&args.engine);
    let nominal_scale = single_load_scale(&args.engine)?;
    let layout = Layout::graph(&case, &Default::default())?;
    // Nominal point, the stress grid (at most), stressed point, report.
    let meter = Progress::new(STRESS_GRID.count() + 3, "steps");
    let note = |msg: &str| meter.note(&format!("[{:7.2} s] {msg}", t0.elapsed().as_secs_f64()));
    let share = single_renewable_share(&args.engine)?;
    let run = |name, load_scale| -> anyhow::Result<Scenario> {
        scenario(
            &common,
            &case,
            &dyn_data,
            &contingency,
            name,
            OperatingPoint {
                load_scale,
                op_sample: None,
                renewable_share: share,
            },
            &subsets,
            &cfg,
            true,
        )
    };
    let mut scenarios = vec![run("nominal", nominal_scale)?];
    meter.inc("nominal point");
    note("nominal point done; searching the stressed point");
    let search = stress_search(&common, &case, &dyn_data, &contingency, share, &meter)?;
    meter.set_total(search.tried.len() + 3);
    if let Some(l) = search.found {
        scenarios.push(run("stressed", l)?);
    }
    meter.inc("stressed point");
    let settings = settings_markdown(&args.engine, &[("contingency", PAPER_N2.join(", "))]);
    write_reproduction(&scenarios, &search, &layout, &settings, &out)?;
    meter.inc("report");
    meter.finish();
    for sc in &scenarios {
        println!(
            "\n== {} operating point (load scale {:.2}) ==",
            sc.name, sc.load_scale
        );
        match &sc.report {
            Some(r) => print_tables(r),
            None => println!(
                "The band 0.9–1.12 pu holds after the contingency: no remedial action is needed."
            ),
        }
    }
    println!("\n{}", search.summary());
    progress(&format!("report written to {}", out.display()), t0);
    Ok(Outcome::Success)
}

/// Runs `gridswitch switch`.
pub fn run_switch(args: &SwitchArgs) -> anyhow::Result<Outcome> {
    let t0 = Instant::now();
    let case = read_case(&args.case).with_context(|| format!("reading {}", args.case.display()))?;
    let dyn_data =
        read_dyr(&args.dyr, &case).with_context(|| format!("reading {}", args.dyr.display()))?;
    if args.event.is_empty() {
        bail!("give the contingency with at least one --event");
    }
    let common = Common::new(&case, &args.policies, &args.engine, t0)?;
    let n = common.policy_count();
    let mut subsets: Vec<Vec<usize>> = (0..n).map(|p| vec![p]).collect();
    if n > 1 {
        subsets.push((0..n).collect());
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("gridswitch-switch"));
    let cfg = switch_config(&args.engine);
    let sc = scenario(
        &common,
        &case,
        &dyn_data,
        &args.event,
        "given",
        OperatingPoint {
            load_scale: single_load_scale(&args.engine)?,
            op_sample: None,
            renewable_share: single_renewable_share(&args.engine)?,
        },
        &subsets,
        &cfg,
        args.enumerate,
    )?;
    let (Some(report), Some(s0)) = (&sc.report, &sc.s0) else {
        println!("The band 0.9–1.12 pu holds after the contingency: no remedial action is needed.");
        return Ok(Outcome::Success);
    };
    progress("experiments done", t0);
    print_tables(report);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let layout = netdraw::layout_for(&case, None, 1)?;
    let mut md = String::from("# gridswitch policy-switching report\n\n");
    let (section, network) = write_scenario(&sc.world, s0, report, &layout, &out, "", "")?;
    md.push_str(&section);
    let events: Vec<String> = args.event.iter().map(ToString::to_string).collect();
    md.push_str(&settings_markdown(
        &args.engine,
        &[
            ("case", args.case.display().to_string()),
            ("dynamic data", args.dyr.display().to_string()),
            ("policies", args.policies.clone()),
            ("contingency", events.join("; ")),
        ],
    ));
    write_reports(&out, "gridswitch policy-switching report", &md)?;
    std::fs::write(
        out.join("results.json"),
        serde_json::to_string_pretty(&ResultsJson::of(report, Some(&network)))? + "\n",
    )?;
    if args.enumerate {
        let json = serde_json::json!({
            "enumeration": report.enumeration,
            "check": report.enumeration_check,
        });
        std::fs::write(
            out.join("enumeration.json"),
            serde_json::to_string_pretty(&json)? + "\n",
        )?;
        if let Some(c) = &report.enumeration_check {
            println!(
                "\nBrute force: V_switch = {:.4}; best constant sequence {:.4} ({}); best sequence {:.4} ({}).",
                c.switching,
                c.best_constant,
                if c.at_least_every_constant { "≤ V_switch" } else { "ABOVE V_switch" },
                c.best,
                if c.at_most_the_best { "≥ V_switch" } else { "BELOW V_switch" },
            );
        }
    }
    progress(&format!("report written to {}", out.display()), t0);
    Ok(Outcome::Success)
}

fn switch_config(engine: &EngineArgs) -> SwitchConfig {
    SwitchConfig {
        rollouts: engine.rollouts,
        seed: engine.seed,
        budget: engine.budget,
    }
}

/// Builds the operating point, runs the contingency to the first dispatch and the
/// experiments from there.
#[allow(clippy::too_many_arguments)]
fn scenario(
    common: &Common,
    case: &Case,
    dyn_data: &DynamicData,
    contingency: &[EventSpec],
    name: &'static str,
    point: OperatingPoint,
    subsets: &[Vec<usize>],
    cfg: &SwitchConfig,
    enumerate: bool,
) -> anyhow::Result<Scenario> {
    let load_scale = point.load_scale;
    let base = common.base(case, dyn_data, point, OpNoise::OFF)?;
    let world = base.world(contingency.to_vec())?;
    let mut w = world.worker()?;
    let s0 = world.initial_state(&mut w)?;
    let report = match &s0 {
        Some(s0) => Some(run_experiments(&world, s0, subsets, cfg, enumerate)?),
        None => None,
    };
    Ok(Scenario {
        name,
        load_scale,
        world,
        s0,
        report,
    })
}

/// The stressed-point search: protection alone (noop) at every load scale of the grid.
struct StressSearch {
    /// `(load scale, what protection alone gives at the horizon)`.
    tried: Vec<(f64, String)>,
    /// The smallest load scale at which protection alone does not save the system.
    found: Option<f64>,
}

impl StressSearch {
    fn summary(&self) -> String {
        match self.found {
            Some(l) => format!(
                "Stressed point: load scale {l:.2}, the smallest on the 0.01 grid in [1.00, 1.30] \
                 at which protection alone (noop) does not save the system at the horizon."
            ),
            None => "No load scale on the 0.01 grid in [1.00, 1.30] leaves the system unsaved \
                     under protection alone: no stressed point."
                .into(),
        }
    }
}

/// Walks the load-scale grid upward until protection alone (noop, with the same relays,
/// horizon and value) leaves the system not saved at the horizon. A load scale without a
/// power-flow solution is recorded and passed over.
fn stress_search(
    common: &Common,
    case: &Case,
    dyn_data: &DynamicData,
    contingency: &[EventSpec],
    renewable_share: f64,
    meter: &Progress,
) -> anyhow::Result<StressSearch> {
    let mut search = StressSearch {
        tried: Vec::new(),
        found: None,
    };
    for k in STRESS_GRID {
        let load_scale = f64::from(k) / 100.0;
        meter.inc(&format!("stress search at load scale {load_scale:.2}"));
        let point = OperatingPoint {
            load_scale,
            op_sample: None,
            renewable_share,
        };
        let mut base = match common.base(case, dyn_data, point, OpNoise::OFF) {
            Ok(b) => b,
            Err(e) => {
                search
                    .tried
                    .push((load_scale, format!("no operating point ({e:#})")));
                continue;
            }
        };
        base.policies = vec![Box::new(ras_policies::Noop)];
        let world = base.world(contingency.to_vec())?;
        let mut w = world.worker()?;
        let Some(s0) = world.initial_state(&mut w)? else {
            search
                .tried
                .push((load_scale, "band holds: no dispatch needed".into()));
            continue;
        };
        let r = rollout(&world, &mut w, &s0, 0, None)?;
        let end = r.stages.last().map_or(&s0.outcome, |x| &x.outcome);
        let saved = end.band_ok && !end.collapsed && end.served_mva > 0.0;
        search.tried.push((
            load_scale,
            format!(
                "band broken at {:.1} s; at the horizon ({:.1} s) {} with {:.0} MVA served",
                s0.outcome.t,
                end.t,
                if saved {
                    "saved"
                } else if end.collapsed {
                    "collapsed"
                } else {
                    "not saved"
                },
                policy_switch::counted_load_mva(end)
            ),
        ));
        if !saved {
            search.found = Some(load_scale);
            break;
        }
    }
    Ok(search)
}

fn print_tables(r: &Report) {
    println!(
        "\nTable 1 — value functions (L_total = {:.0} MVA, value = {:?})",
        r.l_total_mva, r.value_kind
    );
    println!(
        "{:<4} {:<14} {:>8} {:>12}  path",
        "exp", "policies", "V", "load [MVA]"
    );
    for (k, e) in r.experiments.iter().enumerate() {
        println!(
            "{:<4} {:<14} {:>8.3} {:>12.0}  {}",
            k + 1,
            e.policies.join(" & "),
            e.value,
            e.operational_load_mva,
            e.path.join(" → ")
        );
    }
    println!("\nTable 2 — full enumeration (* = the switching path)");
    for s in &r.enumeration {
        let mark = if s.acted == r.chosen_path && !r.chosen_path.is_empty() {
            "*"
        } else {
            " "
        };
        let cells: Vec<String> = s
            .stages
            .iter()
            .map(|st| {
                let star = match st.status {
                    "not_needed" => "**",
                    "unavailable" => "*",
                    _ => "",
                };
                match (st.operational_load_mva, st.saved, st.reward) {
                    (Some(l), Some(b), Some(rw)) => format!(
                        "{}{star}: L={:.0} B={} R={:.3} lost b/g/l/ln={}/{}/{}/{}",
                        st.policy,
                        l,
                        if b { "YES" } else { "NO" },
                        rw,
                        st.buses_lost.unwrap_or(0),
                        st.generators_lost.unwrap_or(0),
                        st.full_loads_lost.unwrap_or(0),
                        st.lines_lost.unwrap_or(0)
                    ),
                    _ => "-".to_string(),
                }
            })
            .collect();
        println!("{mark} V={:.3}  {}", s.value, cells.join(" | "));
    }
    println!(
        "\nTheorem 1 (V_PS ≥ max single-policy V): {}; switching path is {}the best enumerated sequence (best V = {}).",
        if r.theorem1_holds { "holds" } else { "VIOLATED" },
        if r.chosen_is_best { "" } else { "not " },
        fmt_opt(r.best_enumerated_value)
    );
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.3}"))
}

#[derive(serde::Serialize)]
struct ResultsJson<'a> {
    #[serde(flatten)]
    report: &'a Report,
    decisions: Vec<&'a policy_switch::DecisionRecord>,
    /// Network states for drawing (absent in files of earlier versions).
    #[serde(skip_serializing_if = "Option::is_none")]
    network: Option<&'a NetworkJson>,
}

/// The network states of one operating point: `path[0]` at the first dispatch and
/// `path[k]` at the end of stage k of the switching path; `sequences[n]` at the end of
/// Table 2 sequence n + 1.
#[derive(serde::Serialize, Default)]
struct NetworkJson {
    path: Vec<NetworkState>,
    sequences: Vec<NetworkState>,
}

impl<'a> ResultsJson<'a> {
    fn of(report: &'a Report, network: Option<&'a NetworkJson>) -> Self {
        let n = report
            .experiments
            .iter()
            .map(|e| e.policies.len())
            .max()
            .unwrap_or(0);
        let whole = report.experiments.iter().find(|e| e.policies.len() == n);
        ResultsJson {
            report,
            decisions: whole
                .map(|e| e.run.decisions.iter().collect())
                .unwrap_or_default(),
            network,
        }
    }
}

#[derive(serde::Serialize)]
struct ScenarioJson<'a> {
    name: &'a str,
    load_scale: f64,
    /// `None`: the band holds after the contingency, nothing needed.
    #[serde(flatten)]
    results: Option<ResultsJson<'a>>,
}

#[derive(serde::Serialize)]
struct ReproductionJson<'a> {
    /// The nominal point, with the keys of earlier versions.
    #[serde(flatten)]
    nominal: Option<ResultsJson<'a>>,
    scenarios: Vec<ScenarioJson<'a>>,
    stress_search: StressJson,
}

#[derive(serde::Serialize)]
struct StressJson {
    criterion: &'static str,
    found: Option<f64>,
    tried: Vec<serde_json::Value>,
}

const STRESS_CRITERION: &str = "the smallest load scale on a 0.01 grid in [1.00, 1.30] at which \
    the paper's N-2 under protection alone (noop) is not saved at the horizon (first dispatch + \
    stages × dispatch interval); load scales without a power-flow solution are passed over";

fn write_reproduction(
    scenarios: &[Scenario],
    search: &StressSearch,
    layout: &Layout,
    settings: &str,
    out: &Path,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut md = String::from("# gridswitch reproduction report\n\n");
    md.push_str(
        "The paper's N-2 (branches 19–20 and 2–25 opened at 1 s) on the embedded IEEE 39 data, \
         at two operating points. Every experiment and every enumerated sequence runs to the \
         horizon: where the band holds at a dispatch time no RAS acts (`**`, recorded `none`) \
         but the stage is still simulated under protection.\n\n",
    );
    let mut networks: Vec<Option<NetworkJson>> = Vec::new();
    for sc in scenarios {
        md.push_str(&format!(
            "## {} operating point (load scale {:.2})\n\n",
            capitalised(sc.name),
            sc.load_scale
        ));
        if sc.name == "stressed" {
            md.push_str(&format!("Criterion: {STRESS_CRITERION}.\n\n"));
            md.push_str(&stress_table(search));
        }
        match (&sc.report, &sc.s0) {
            (Some(r), Some(s0)) => {
                let (prefix, label) = if sc.name == "nominal" {
                    ("", "")
                } else {
                    ("stressed_", "Stressed point: ")
                };
                let (section, net) = write_scenario(&sc.world, s0, r, layout, out, prefix, label)?;
                md.push_str(&section);
                networks.push(Some(net));
            }
            _ => {
                md.push_str(
                    "The band 0.9–1.12 pu holds after the contingency: no remedial action is needed.\n\n",
                );
                networks.push(None);
            }
        }
    }
    if search.found.is_none() {
        md.push_str("## Stressed operating point\n\n");
        md.push_str(&format!("Criterion: {STRESS_CRITERION}.\n\n"));
        md.push_str(&stress_table(search));
        md.push_str(&format!("{}\n", search.summary()));
    }
    md.push_str(settings);
    let json = ReproductionJson {
        nominal: scenarios
            .first()
            .and_then(|s| s.report.as_ref())
            .map(|r| ResultsJson::of(r, networks.first().and_then(Option::as_ref))),
        scenarios: scenarios
            .iter()
            .zip(&networks)
            .map(|(s, net)| ScenarioJson {
                name: s.name,
                load_scale: s.load_scale,
                results: s.report.as_ref().map(|r| ResultsJson::of(r, net.as_ref())),
            })
            .collect(),
        stress_search: StressJson {
            criterion: STRESS_CRITERION,
            found: search.found,
            tried: search
                .tried
                .iter()
                .map(|(l, what)| serde_json::json!({"load_scale": l, "noop": what}))
                .collect(),
        },
    };
    std::fs::write(
        out.join("results.json"),
        serde_json::to_string_pretty(&json)? + "\n",
    )?;
    write_reports(out, "gridswitch reproduction report", &md)
}

/// Writes `report.md` and the self-contained `report.html` made from it.
fn write_reports(out: &Path, title: &str, md: &str) -> anyhow::Result<()> {
    std::fs::write(out.join("report.md"), md)?;
    let html = crate::html::from_markdown(title, md, out)?;
    std::fs::write(out.join("report.html"), html)?;
    Ok(())
}

/// The settings a run used, as a Markdown section.
fn settings_markdown(e: &EngineArgs, extra: &[(&str, String)]) -> String {
    let mut rows: Vec<(&str, String)> = extra.to_vec();
    rows.extend([
        ("value", format!("{:?}", e.value).to_lowercase()),
        ("rollouts per policy and decision", e.rollouts.to_string()),
        ("rollout budget", e.budget.to_string()),
        ("seed", e.seed.to_string()),
        (
            "load noise (relative σ per stage)",
            e.load_noise.to_string(),
        ),
        ("dispatch interval [s]", e.dispatch.to_string()),
        ("stages", e.stages.to_string()),
        ("N-1 limit margin", e.margin.to_string()),
        (
            "L_total [MVA]",
            e.l_total
                .map_or("the case's total load".into(), |l| l.to_string()),
        ),
        (
            "relay settings",
            e.relays
                .as_ref()
                .map_or("the documented defaults (docs/relays.md)".into(), |p| {
                    p.display().to_string()
                }),
        ),
        ("load scale", e.load_scale.clone()),
        (
            "line limits",
            e.limits
                .as_ref()
                .map_or("N-1 limits of the case plus the margin".into(), |p| {
                    p.display().to_string()
                }),
        ),
        ("gridswitch version", env!("CARGO_PKG_VERSION").to_string()),
    ]);
    let mut s = String::from("\n## Settings\n\n| Setting | Value |\n|---|---|\n");
    for (k, v) in rows {
        s.push_str(&format!("| {k} | {} |\n", v.replace('|', "\\|")));
    }
    s.push('\n');
    s
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn stress_table(search: &StressSearch) -> String {
    let mut s = String::from("| Load scale | Protection alone (noop) |\n|---|---|\n");
    for (l, what) in &search.tried {
        s.push_str(&format!("| {l:.2} | {what} |\n"));
    }
    s.push('\n');
    s
}

/// Writes the plots and network pictures of one operating point (file names start with
/// `prefix`, titles with `label`) and returns its Markdown section (Tables 1 and 2, the
/// plots, the pictures) and the network states drawn.
fn write_scenario(
    world: &World,
    s0: &MdpState,
    report: &Report,
    layout: &Layout,
    out: &Path,
    prefix: &str,
    label: &str,
) -> anyhow::Result<(String, NetworkJson)> {
    let names: Vec<String> = world.policies().iter().map(|p| p.name()).collect();
    let mut md = markdown(report);
    for (k, e) in report.experiments.iter().enumerate() {
        let path: Vec<Option<usize>> = e
            .path
            .iter()
            .map(|p| names.iter().position(|n| n == p))
            .collect();
        let points = replay(world, s0, &path)?;
        let mut traj = Trajectory::new(vec!["V_min".into(), "V_max".into(), "served_MVA".into()]);
        for p in &points {
            traj.push(p.t, &[p.v_min, p.v_max, p.served_mva]);
        }
        let title = format!(
            "Experiment {}: Π = {{{}}}, path {}",
            k + 1,
            e.policies.join(", "),
            e.path.join(" → ")
        );
        let file = format!("{prefix}experiment{}.png", k + 1);
        save(
            &out.join(&file),
            &TrajectoryFigure {
                traj: &traj,
                title: &title,
                panels: vec![
                    Panel {
                        title: "Voltage envelope of energised buses",
                        y_label: "V [pu]",
                        prefix: "V_",
                    },
                    Panel {
                        title: "Served load",
                        y_label: "MVA",
                        prefix: "served",
                    },
                ],
            },
        )?;
        md.push_str(&format!("\n![{title}]({file})\n"));
    }
    let whole = report
        .experiments
        .iter()
        .find(|e| e.policies.len() == names.len());
    if let Some(e) = whole {
        let mut traj = Trajectory::new(names.iter().map(|n| format!("V̂ {n}")).collect());
        for d in &e.run.decisions {
            let row: Vec<f64> = d.estimates.iter().map(|x| x.mean).collect();
            traj.push(d.t, &row);
        }
        if !traj.is_empty() {
            let file = format!("{prefix}decisions.png");
            save(
                &out.join(&file),
                &TrajectoryFigure {
                    traj: &traj,
                    title: "Policy-switching decisions: estimated value per policy at each dispatch time",
                    panels: vec![Panel { title: "Estimates", y_label: "V̂", prefix: "V̂" }],
                },
            )?;
            md.push_str(&format!("\n![decisions]({file})\n"));
        }
    }
    md.push('\n');
    let index = |p: &String| names.iter().position(|n| n == p);
    let picture = |st: &NetworkState, title: &str, file: &str, md: &mut String| {
        let d = Diagram {
            case: world.case(),
            layout,
            state: Some(st),
            title,
            machine_models: None,
        };
        md.push_str(&format!("![{title}]({file})\n\n"));
        netdraw::draw(&d).save(&out.join(file))
    };
    let mut network = NetworkJson::default();
    if let Some(e) = whole {
        let path: Vec<Option<usize>> = e.path.iter().map(index).collect();
        network.path = replay_states(world, s0, &path, true)?.1;
        md.push_str(
            "### Network at each stage of the switching path\n\n\
             Colour: island; grey: de-energised; red (purple) ring: below (above) the band; \
             dashed: open branch; squares: generation, triangles: demand (area ∝ MW, hollow part shed).\n\n",
        );
        for (k, st) in network.path.iter().enumerate() {
            let what = match k {
                0 => format!("first dispatch, t = {:.1} s", st.t),
                k => format!("after stage {k} ({}), t = {:.1} s", e.path[k - 1], st.t),
            };
            let title = capitalised(&format!("{label}switching path, {what}"));
            picture(
                st,
                &title,
                &format!("{prefix}network_stage{k}.svg"),
                &mut md,
            )?;
        }
    }
    if !report.enumeration.is_empty() && report.enumeration.len() <= SEQUENCE_PICTURES {
        md.push_str("### Final state of every Table 2 sequence\n\n");
        for (n, seq) in report.enumeration.iter().enumerate() {
            let path: Vec<Option<usize>> = seq.sequence.iter().map(index).collect();
            let states = replay_states(world, s0, &path, true)?.1;
            let Some(last) = states.last() else { continue };
            let title = format!(
                "{label}Sequence {} {} (V = {:.3}), t = {:.1} s",
                n + 1,
                seq.sequence.join("-"),
                seq.value,
                last.t
            );
            picture(
                last,
                &title,
                &format!("{prefix}network_seq{}.svg", n + 1),
                &mut md,
            )?;
            network.sequences.push(last.clone());
        }
    }
    Ok((md, network))
}

fn markdown(r: &Report) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "First dispatch at t = {:.1} s (the band first broken). L_total = {:.0} MVA. Value: {:?}.\n\n",
        r.t_first_dispatch, r.l_total_mva, r.value_kind
    ));
    s.push_str("### Table 1\n\n| Experiment | Policies | V | Operational load [MVA] | Path |\n|---|---|---|---|---|\n");
    for (k, e) in r.experiments.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} | {:.3} | {:.0} | {} |\n",
            k + 1,
            e.policies.join(" & "),
            e.value,
            e.operational_load_mva,
            e.path.join(" → ")
        ));
    }
    s.push_str("\n### Table 2: full enumeration\n\n| Sequence | Stage | Policy | L [MVA] | Saved | Reward | Buses lost | Gens lost | Full loads lost | Lines lost |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for e in &r.enumeration {
        let chosen = !r.chosen_path.is_empty() && e.acted == r.chosen_path;
        for (k, st) in e.stages.iter().enumerate() {
            let seq = if k == 0 {
                format!(
                    "{}{} (V = {:.3})",
                    e.sequence.join("-"),
                    if chosen { " **(switching path)**" } else { "" },
                    e.value
                )
            } else {
                String::new()
            };
            let opt = |v: Option<usize>| v.map_or("-".to_string(), |v| v.to_string());
            s.push_str(&format!(
                "| {seq} | {} | {}{} | {} | {} | {} | {} | {} | {} | {} |\n",
                k + 1,
                st.policy,
                match st.status {
                    "not_needed" => "**",
                    "unavailable" => "*",
                    _ => "",
                },
                st.operational_load_mva
                    .map_or("-".into(), |l| format!("{l:.0}")),
                st.saved.map_or("-", |b| if b { "YES" } else { "NO" }),
                st.reward.map_or("-".into(), |x| format!("{x:.3}")),
                opt(st.buses_lost),
                opt(st.generators_lost),
                opt(st.full_loads_lost),
                opt(st.lines_lost)
            ));
        }
    }
    s.push_str(
        "\n`**` not needed: the band held at the dispatch time, no RAS acted and the stage ran under protection alone; `*` no action available (no further islanding level), the stage ran under protection alone; (ended) the system had already blacked out or collapsed.\n\n",
    );
    s.push_str(&format!(
        "Theorem 1 (experiment over the whole set ≥ every single-policy experiment): **{}**. \
         The switching path {} is {}one of the best enumerated sequences (best V = {}).\n",
        if r.theorem1_holds {
            "holds"
        } else {
            "violated"
        },
        r.chosen_path.join(" → "),
        if r.chosen_is_best { "" } else { "not " },
        fmt_opt(r.best_enumerated_value)
    ));
    s
}

impl From<crate::args::ValueArg> for ValueKind {
    fn from(v: crate::args::ValueArg) -> Self {
        match v {
            crate::args::ValueArg::Terminal => ValueKind::Terminal,
            crate::args::ValueArg::Sum => ValueKind::Sum,
        }
    }
}
