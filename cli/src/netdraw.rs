//! Network diagrams: buses coloured by island (grey when de-energised, a red or purple
//! ring when out of the band), branches dashed when open, generators (squares) and loads
//! (triangles) sized by MW, the shed part of a load left hollow.

use std::path::Path;

use anyhow::Context;
use grid_model::io::dyr::DynamicData;
use grid_model::network::{Layout, LayoutOptions};
use grid_model::Case;
use policy_switch::NetworkState;

use crate::svg::{Anchor, Meta, Rgb, Style, Svg, PALETTE};

/// Bus numbers are written on pictures of at most this many buses.
pub const LABEL_LIMIT: usize = 120;

const GREY: Rgb = Rgb(180, 180, 180);
const DARK: Rgb = Rgb(60, 60, 60);
const LOW: Rgb = Rgb(214, 39, 40);
const HIGH: Rgb = Rgb(148, 0, 211);
const GEN: Rgb = Rgb(20, 110, 60);
const LOAD: Rgb = Rgb(230, 140, 20);

/// What to draw.
pub struct Diagram<'a> {
    /// The case.
    pub case: &'a Case,
    /// Bus positions (`y` up).
    pub layout: &'a Layout,
    /// The state to show (`None`: the case as given, every in-service element live).
    pub state: Option<&'a NetworkState>,
    /// Title line.
    pub title: &'a str,
    /// Machine model of each generator, for the tooltips (from the DYR data), if known.
    pub machine_models: Option<&'a [Option<String>]>,
}

/// Checks that `state` belongs to `case` (same buses, branches, generators and loads).
pub fn check_state(case: &Case, state: &NetworkState) -> anyhow::Result<()> {
    let numbers: Vec<u32> = case.buses.iter().map(|b| b.number).collect();
    let same = numbers == state.bus_number
        && state.bus_island.len() == numbers.len()
        && state.bus_vm.len() == numbers.len()
        && state.branch_on.len() == case.branches.len()
        && state.generator_on.len() == case.generators.len()
        && state.load_served.len() == case.loads.len();
    if !same {
        anyhow::bail!(
            "the state is of another case ({} buses, {} branches; the case has {} and {})",
            state.bus_number.len(),
            state.branch_on.len(),
            numbers.len(),
            case.branches.len()
        );
    }
    Ok(())
}

/// The element-by-element view the drawing uses, from a state or from the case.
struct View {
    island: Vec<Option<u32>>,
    vm: Vec<f64>,
    branch_on: Vec<bool>,
    gen_on: Vec<bool>,
    served: Vec<f64>,
    band: Option<[f64; 2]>,
    t: Option<f64>,
}

impl View {
    fn of(case: &Case, state: Option<&NetworkState>) -> View {
        if let Some(s) = state {
            return View {
                island: s.bus_island.clone(),
                vm: s.bus_vm.clone(),
                branch_on: s.branch_on.clone(),
                gen_on: s.generator_on.clone(),
                served: s.load_served.clone(),
                band: Some(s.band),
                t: Some(s.t),
            };
        }
        let (branch_on, bus_on) = grid_model::network::Topology::case_status(case);
        let islands = grid_model::network::Topology::new(case).islands(&branch_on, &bus_on);
        View {
            island: islands.of_bus.clone(),
            vm: case.buses.iter().map(|b| b.vm).collect(),
            branch_on,
            gen_on: case.generators.iter().map(|g| g.in_service).collect(),
            served: case
                .loads
                .iter()
                .map(|l| f64::from(u8::from(l.in_service)))
                .collect(),
            band: None,
            t: None,
        }
    }

    fn out_of_band(&self, b: usize) -> Option<Rgb> {
        let [lo, hi] = self.band?;
        self.island[b]?;
        let v = self.vm[b];
        if v < lo {
            Some(LOW)
        } else if v > hi {
            Some(HIGH)
        } else {
            None
        }
    }
}

/// Left and right margin of a diagram, px.
const MARGIN: f64 = 30.0;

/// Where the layout lands on the picture.
struct Frame<'a> {
    layout: &'a Layout,
    width: f64,
    height: f64,
    scale: f64,
    x0: f64,
    y1: f64,
    offset: f64,
    /// Median branch length on screen, px: sets the size of everything else.
    spacing: f64,
}

impl<'a> Frame<'a> {
    const TOP: f64 = 64.0;
    const BOTTOM: f64 = 56.0;

    fn new(case: &Case, layout: &'a Layout) -> Frame<'a> {
        let n = case.buses.len();
        let [x0, y0, x1, y1] = layout.bounds();
        let (span_x, span_y) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
        let width: f64 = if n > 400 { 1400.0 } else { 960.0 };
        let scale = (width - 2.0 * MARGIN) / span_x;
        let height = (span_y * scale + Self::TOP + Self::BOTTOM).clamp(420.0, 1600.0);
        let scale = scale.min((height - Self::TOP - Self::BOTTOM) / span_y);
        let mut f = Frame {
            layout,
            width,
            height,
            scale,
            x0,
            y1,
            offset: (width - 2.0 * MARGIN - span_x * scale) / 2.0,
            spacing: 40.0,
        };
        let mut lengths: Vec<f64> = case
            .branches
            .iter()
            .filter(|br| br.from < n && br.to < n && br.from != br.to)
            .map(|br| {
                let (a, b) = (f.px(br.from), f.px(br.to));
                (a[0] - b[0]).hypot(a[1] - b[1])
            })
            .collect();
        lengths.sort_by(f64::total_cmp);
        f.spacing = lengths.get(lengths.len() / 2).copied().unwrap_or(40.0);
        f
    }

    fn px(&self, b: usize) -> [f64; 2] {
        let p = self.layout.pos[b];
        [
            MARGIN + (p[0] - self.x0) * self.scale + self.offset,
            Self::TOP + (self.y1 - p[1]) * self.scale,
        ]
    }
}

/// A per-branch quantity on the network: branches with a value drawn from light to `high`
/// (and thicker) by value / max, the others thin and grey; buses small and neutral.
pub fn branch_map(
    case: &Case,
    layout: &Layout,
    title: &str,
    subtitle: &str,
    value: &[Option<f64>],
    high: Rgb,
) -> Svg {
    let n = case.buses.len();
    let frame = Frame::new(case, layout);
    let h = frame.spacing;
    let mut svg = Svg::new(frame.width, frame.height);
    let vmax = value.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
    let w = (0.05 * h).clamp(0.6, 2.0);
    let mut order: Vec<usize> = (0..case.branches.len().min(value.len())).collect();
    // Highest values last, on top.
    order.sort_by(|&a, &b| {
        value[a]
            .unwrap_or(-1.0)
            .total_cmp(&value[b].unwrap_or(-1.0))
    });
    for k in order {
        let br = &case.branches[k];
        if br.from >= n || br.to >= n {
            continue;
        }
        let id = format!(
            "{}-{}({})",
            case.buses[br.from].number,
            case.buses[br.to].number,
            br.ckt.trim()
        );
        let (style, title) = match value[k] {
            Some(v) => {
                let t = if vmax > 0.0 { v / vmax } else { 0.0 };
                let c = Rgb(230, 230, 230).mix(high, 0.15 + 0.85 * t);
                (
                    Style::stroke(c, w * (1.0 + 3.0 * t)),
                    format!("{id}: {v:.4}"),
                )
            }
            None => (
                Style::stroke(GREY.mix(Rgb(255, 255, 255), 0.4), w),
                format!("{id}: no contingency"),
            ),
        };
        svg.line(
            frame.px(br.from),
            frame.px(br.to),
            &style,
            Meta {
                class: Some("branch"),
                title: Some(&title),
                extra: None,
            },
        );
    }
    let r = (0.08 * h).clamp(1.0, 4.0);
    for b in 0..n {
        let t = format!("bus {}", case.buses[b].number);
        let extra = format!("data-bus=\"{}\"", case.buses[b].number);
        svg.circle(
            frame.px(b),
            r,
            &Style::fill(Rgb(90, 90, 90)),
            Meta {
                class: Some("bus"),
                title: Some(&t),
                extra: Some(&extra),
            },
        );
    }
    svg.text([MARGIN, 22.0], title, 15.0, Rgb(0, 0, 0), Anchor::Start);
    svg.text([MARGIN, 42.0], subtitle, 11.5, DARK, Anchor::Start);
    let y = frame.height - 22.0;
    for (i, t) in [0.0, 0.5, 1.0].into_iter().enumerate() {
        let x = MARGIN + 150.0 * i as f64;
        let c = Rgb(230, 230, 230).mix(high, 0.15 + 0.85 * t);
        svg.line(
            [x, y - 4.0],
            [x + 24.0, y - 4.0],
            &Style::stroke(c, w * (1.0 + 3.0 * t)),
            Meta::default(),
        );
        svg.text(
            [x + 30.0, y],
            &format!("{:.3}", vmax * t),
            10.5,
            DARK,
            Anchor::Start,
        );
    }
    svg
}

/// Draws `d`: one `circle.bus` per bus, one `line.branch` per branch, glyphs for the MW of
/// generation and demand at each bus, a summary line and a legend.
pub fn draw(d: &Diagram) -> Svg {
    let case = d.case;
    let n = case.buses.len();
    let view = View::of(case, d.state);
    let frame = Frame::new(case, d.layout);
    let (width, height, margin, h) = (frame.width, frame.height, MARGIN, frame.spacing);
    let px = |b: usize| frame.px(b);
    let r_bus = (if n > 400 { 0.11 } else { 0.16 } * h).clamp(1.5, 7.0);
    let glyph_max = (0.45 * h).clamp(3.0, 16.0);
    let line_w = (0.05 * h).clamp(0.6, 2.0);

    let mut svg = Svg::new(width, height);
    let live_colour = |b: usize| match view.island[b] {
        Some(k) => PALETTE[k as usize % PALETTE.len()],
        None => GREY,
    };

    for (k, br) in case.branches.iter().enumerate() {
        if br.from >= n || br.to >= n {
            continue;
        }
        let on = view.branch_on[k];
        let live = on && view.island[br.from].is_some() && view.island[br.to].is_some();
        let style = Style {
            stroke: Some(if live {
                (live_colour(br.from).mix(DARK, 0.35), line_w)
            } else {
                (GREY, line_w)
            }),
            dash: (!on).then_some("5 4"),
            ..Style::default()
        };
        let num = |b: usize| case.buses[b].number;
        let title = format!(
            "{}-{}({}) {}",
            num(br.from),
            num(br.to),
            br.ckt.trim(),
            if on { "closed" } else { "open" }
        );
        svg.line(
            px(br.from),
            px(br.to),
            &style,
            Meta {
                class: Some(if on { "branch" } else { "branch open" }),
                title: Some(&title),
                extra: None,
            },
        );
    }

    let mut gen_mw = vec![(0.0, 0.0); n];
    for (g, gen) in case.generators.iter().enumerate() {
        if gen.bus < n && gen.in_service {
            let mw = gen.pg.max(0.0) * case.base_mva;
            gen_mw[gen.bus].0 += mw;
            if view.gen_on[g] {
                gen_mw[gen.bus].1 += mw;
            }
        }
    }
    let mut load_mw = vec![(0.0, 0.0); n];
    for (l, load) in case.loads.iter().enumerate() {
        if load.bus < n && load.in_service {
            let mw = load.p_at(1.0).max(0.0) * case.base_mva;
            load_mw[load.bus].0 += mw;
            load_mw[load.bus].1 += mw * view.served[l].clamp(0.0, 1.0);
        }
    }
    let max_mw = gen_mw
        .iter()
        .chain(&load_mw)
        .map(|x| x.0)
        .fold(0.0, f64::max)
        .max(1e-9);
    let size = |mw: f64| glyph_max * (mw / max_mw).sqrt();
    for b in 0..n {
        let c = px(b);
        let (total, on) = gen_mw[b];
        if total > 0.0 {
            let s = size(total).max(2.0);
            let at = [c[0] + 0.7 * r_bus, c[1] - 0.7 * r_bus - s];
            let title = format!(
                "generation at bus {}: {on:.0} of {total:.0} MW in service",
                case.buses[b].number
            );
            let meta = Meta {
                class: Some("gen"),
                title: Some(&title),
                extra: None,
            };
            let style = if on > 0.0 {
                Style {
                    fill: Some(GEN),
                    stroke: Some((DARK, 0.6)),
                    ..Style::default()
                }
            } else {
                Style {
                    stroke: Some((GREY, 1.0)),
                    dash: Some("2 2"),
                    ..Style::default()
                }
            };
            svg.rect(at, [s, s], &style, meta);
        }
        let (total, served) = load_mw[b];
        if total > 0.0 {
            let s = size(total).max(2.5);
            let apex = [c[0] - 0.7 * r_bus - s / 2.0, c[1] + 0.7 * r_bus + s];
            let tri = |k: f64| {
                let (w, hh) = (s * k, s * k);
                vec![
                    [apex[0] - w / 2.0, apex[1] - hh],
                    [apex[0] + w / 2.0, apex[1] - hh],
                    apex,
                ]
            };
            let shed = total - served;
            let title = format!(
                "load at bus {}: {served:.0} of {total:.0} MW served{}",
                case.buses[b].number,
                if shed > 0.5 {
                    format!(", {shed:.0} MW shed")
                } else {
                    String::new()
                }
            );
            let outline = if shed > 0.5 { LOW } else { DARK };
            svg.polygon(
                &tri(1.0),
                &Style {
                    stroke: Some((outline, 0.8)),
                    ..Style::default()
                },
                Meta {
                    class: Some("load"),
                    title: Some(&title),
                    extra: None,
                },
            );
            if served > 0.0 {
                svg.polygon(
                    &tri((served / total).sqrt()),
                    &Style::fill(LOAD),
                    Meta::default(),
                );
            }
        }
    }

    let labels = n <= LABEL_LIMIT;
    for b in 0..n {
        let c = px(b);
        let bus = &case.buses[b];
        let ring = view.out_of_band(b);
        let style = Style {
            fill: Some(live_colour(b)),
            stroke: Some(match ring {
                Some(col) => (col, (0.45 * r_bus).max(1.5)),
                None => (Rgb(255, 255, 255), 0.8),
            }),
            ..Style::default()
        };
        let state = match view.island[b] {
            Some(k) => format!(
                "island {}, V = {:.3} pu{}",
                k + 1,
                view.vm[b],
                match ring {
                    Some(LOW) => " (below the band)",
                    Some(_) => " (above the band)",
                    None => "",
                }
            ),
            None => "de-energised".into(),
        };
        let title = format!(
            "bus {}{}: {state}",
            bus.number,
            if bus.name.trim().is_empty() {
                String::new()
            } else {
                format!(" {}", bus.name.trim())
            }
        );
        let extra = format!("data-bus=\"{}\"", bus.number);
        svg.circle(
            c,
            if ring.is_some() { r_bus * 1.25 } else { r_bus },
            &style,
            Meta {
                class: Some("bus"),
                title: Some(&title),
                extra: Some(&extra),
            },
        );
        if labels {
            svg.text(
                [c[0] + r_bus + 1.5, c[1] + r_bus + 8.0],
                &bus.number.to_string(),
                9.0,
                DARK,
                Anchor::Start,
            );
        }
    }

    svg.text([margin, 22.0], d.title, 15.0, Rgb(0, 0, 0), Anchor::Start);
    svg.text(
        [margin, 42.0],
        &summary(case, &view, &gen_mw, &load_mw),
        11.5,
        DARK,
        Anchor::Start,
    );
    legend(&mut svg, margin, height - 22.0, view.band.is_some());
    if let Some(models) = d.machine_models {
        let with = models.iter().filter(|m| m.is_some()).count();
        svg.text(
            [width - margin, height - 8.0],
            &format!("{with} of {} generators with a machine model", models.len()),
            9.0,
            GREY.mix(DARK, 0.5),
            Anchor::End,
        );
    }
    svg
}

fn summary(case: &Case, v: &View, gen_mw: &[(f64, f64)], load_mw: &[(f64, f64)]) -> String {
    let islands: std::collections::BTreeSet<u32> = v.island.iter().flatten().copied().collect();
    let dead = v.island.iter().filter(|i| i.is_none()).count();
    let open = v.branch_on.iter().filter(|on| !**on).count();
    let out = (0..v.island.len())
        .filter(|&b| v.out_of_band(b).is_some())
        .count();
    let (lt, ls) = load_mw
        .iter()
        .fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
    let gen: f64 = gen_mw.iter().map(|x| x.1).sum();
    let mut s = String::new();
    if let Some(t) = v.t {
        s.push_str(&format!("t = {t:.1} s · "));
    }
    s.push_str(&format!(
        "{} buses, {} island{}, {dead} de-energised · {open} of {} branches open",
        case.buses.len(),
        islands.len(),
        if islands.len() == 1 { "" } else { "s" },
        case.branches.len()
    ));
    if v.band.is_some() {
        s.push_str(&format!(" · {out} out of band"));
    }
    s.push_str(&format!(
        " · load served {ls:.0} of {lt:.0} MW ({:.0} %) · generation in service {gen:.0} MW",
        100.0 * ls / lt.max(1e-9)
    ));
    s
}

fn legend(svg: &mut Svg, x: f64, y: f64, band: bool) {
    let mut at = x;
    let mut item = |svg: &mut Svg, label: &str, draw: &dyn Fn(&mut Svg, [f64; 2])| {
        draw(svg, [at + 6.0, y - 4.0]);
        svg.text([at + 20.0, y], label, 10.5, DARK, Anchor::Start);
        at += 30.0 + 6.2 * label.chars().count() as f64;
    };
    item(svg, "bus (colour: island)", &|s, c| {
        s.circle(c, 5.0, &Style::fill(PALETTE[0]), Meta::default());
    });
    item(svg, "de-energised", &|s, c| {
        s.circle(c, 5.0, &Style::fill(GREY), Meta::default());
    });
    if band {
        item(svg, "below / above band", &|s, c| {
            s.circle(
                [c[0] - 3.0, c[1]],
                4.0,
                &Style::stroke(LOW, 2.0),
                Meta::default(),
            );
            s.circle(
                [c[0] + 5.0, c[1]],
                4.0,
                &Style::stroke(HIGH, 2.0),
                Meta::default(),
            );
        });
    }
    item(svg, "open branch", &|s, c| {
        let st = Style {
            stroke: Some((GREY, 1.5)),
            dash: Some("4 3"),
            ..Style::default()
        };
        s.line([c[0] - 6.0, c[1]], [c[0] + 6.0, c[1]], &st, Meta::default());
    });
    item(svg, "generation (area: MW)", &|s, c| {
        s.rect(
            [c[0] - 5.0, c[1] - 5.0],
            [10.0, 10.0],
            &Style::fill(GEN),
            Meta::default(),
        );
    });
    item(svg, "load served / shed (hollow)", &|s, c| {
        let tri = vec![
            [c[0] - 6.0, c[1] - 5.0],
            [c[0] + 6.0, c[1] - 5.0],
            [c[0], c[1] + 6.0],
        ];
        s.polygon(&tri, &Style::stroke(LOW, 1.0), Meta::default());
        let small = vec![
            [c[0] - 3.0, c[1] + 0.5],
            [c[0] + 3.0, c[1] + 0.5],
            [c[0], c[1] + 6.0],
        ];
        s.polygon(&small, &Style::fill(LOAD), Meta::default());
    });
}

/// Bus positions from a `bus,x,y` file, or the seeded graph layout of the case.
pub fn layout_for(case: &Case, coords: Option<&Path>, seed: u64) -> anyhow::Result<Layout> {
    match coords {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Layout::from_csv(&text, case).with_context(|| format!("{}", path.display()))
        }
        None => Ok(Layout::graph(
            case,
            &LayoutOptions {
                seed,
                ..LayoutOptions::default()
            },
        )?),
    }
}

/// The machine model (GENROU, GENSAL, …) of each generator in `dyn_data`.
pub fn machine_models(case: &Case, dyn_data: &DynamicData) -> Vec<Option<String>> {
    let mut out = vec![None; case.generators.len()];
    for r in &dyn_data.records {
        if let Some(g) = r.generator.filter(|&g| g < out.len()) {
            if r.model.starts_with("GEN") && out[g].is_none() {
                out[g] = Some(r.model.clone());
            }
        }
    }
    out
}

/// Which state of a results file to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pick {
    /// The state at the start of stage K of the switching path (0: the first dispatch;
    /// K: the end of stage K).
    Stage(usize),
    /// The final state of Table 2 sequence N (1-based, in the table's order).
    Sequence(usize),
}

/// Reads one network state from the `results.json` of `reproduce` or `switch`; `scenario`
/// picks an operating point of `reproduce` by name (default: the top level, the nominal
/// point).
pub fn read_state(path: &Path, scenario: Option<&str>, pick: Pick) -> anyhow::Result<NetworkState> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let root = match scenario {
        None => &doc,
        Some(name) => doc
            .get("scenarios")
            .and_then(|s| s.as_array())
            .and_then(|s| {
                s.iter()
                    .find(|x| x.get("name").and_then(|n| n.as_str()) == Some(name))
            })
            .ok_or_else(|| anyhow::anyhow!("{}: no scenario `{name}`", path.display()))?,
    };
    let net = root.get("network").ok_or_else(|| {
        anyhow::anyhow!(
            "{}: no `network` states (results written before network states were recorded, \
             or the band held and nothing ran)",
            path.display()
        )
    })?;
    let (key, k, shown) = match pick {
        Pick::Stage(k) => ("path", k, k),
        Pick::Sequence(n) if n >= 1 => ("sequences", n - 1, n),
        Pick::Sequence(_) => anyhow::bail!("sequences are numbered from 1"),
    };
    let list = net
        .get(key)
        .and_then(|l| l.as_array())
        .map_or(&[][..], Vec::as_slice);
    let item = list.get(k).ok_or_else(|| {
        anyhow::anyhow!(
            "{}: {} {shown} not recorded ({} available)",
            path.display(),
            if key == "path" { "stage" } else { "sequence" },
            list.len()
        )
    })?;
    serde_json::from_value(item.clone())
        .with_context(|| format!("{}: network state", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case39() -> Case {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/matpower/case39.m");
        grid_model::io::read_case(&path).expect("case39")
    }

    fn count(doc: &roxmltree::Document, tag: &str, class: &str) -> usize {
        doc.descendants()
            .filter(|n| n.has_tag_name(tag))
            .filter(|n| {
                n.attribute("class")
                    .is_some_and(|c| c.split(' ').any(|w| w == class))
            })
            .count()
    }

    #[test]
    fn the_diagram_parses_as_xml_with_one_element_per_bus_and_branch() {
        let case = case39();
        let layout = Layout::graph(&case, &LayoutOptions::default()).unwrap();
        let d = Diagram {
            case: &case,
            layout: &layout,
            state: None,
            title: "IEEE 39 <&>",
            machine_models: None,
        };
        let text = draw(&d).finish();
        let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert_eq!(count(&doc, "circle", "bus"), case.buses.len());
        assert_eq!(count(&doc, "line", "branch"), case.branches.len());
        let buses: std::collections::BTreeSet<&str> = doc
            .descendants()
            .filter_map(|n| n.attribute("data-bus"))
            .collect();
        assert_eq!(buses.len(), 39);
        assert_eq!(count(&doc, "line", "open"), 0);
        let gens = case
            .generators
            .iter()
            .map(|g| g.bus)
            .collect::<std::collections::BTreeSet<_>>()
            .len();
        assert_eq!(count(&doc, "rect", "gen"), gens);
    }

    #[test]
    fn a_state_marks_open_branches_dead_buses_shed_load_and_the_band() {
        let case = case39();
        let layout = Layout::graph(&case, &LayoutOptions::default()).unwrap();
        let n = case.buses.len();
        let mut state = NetworkState {
            t: 12.0,
            bus_number: case.buses.iter().map(|b| b.number).collect(),
            bus_island: vec![Some(0); n],
            bus_vm: vec![1.0; n],
            branch_on: vec![true; case.branches.len()],
            generator_on: vec![true; case.generators.len()],
            load_served: vec![1.0; case.loads.len()],
            band: [0.9, 1.12],
        };
        state.branch_on[0] = false;
        state.branch_on[5] = false;
        state.bus_island[3] = None;
        state.bus_island[7] = Some(1);
        state.bus_vm[10] = 0.85;
        state.bus_vm[11] = 1.2;
        state.load_served[0] = 0.5;
        check_state(&case, &state).unwrap();
        let d = Diagram {
            case: &case,
            layout: &layout,
            state: Some(&state),
            title: "t",
            machine_models: None,
        };
        let text = draw(&d).finish();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(count(&doc, "circle", "bus"), n);
        assert_eq!(count(&doc, "line", "open"), 2);
        let bus = |num: u32| {
            doc.descendants()
                .find(|e| e.attribute("data-bus") == Some(&num.to_string()))
                .unwrap()
        };
        assert_eq!(
            bus(case.buses[3].number).attribute("fill"),
            Some(GREY.hex().as_str())
        );
        assert_eq!(
            bus(case.buses[7].number).attribute("fill"),
            Some(PALETTE[1].hex().as_str())
        );
        assert_eq!(
            bus(case.buses[10].number).attribute("stroke"),
            Some(LOW.hex().as_str())
        );
        assert_eq!(
            bus(case.buses[11].number).attribute("stroke"),
            Some(HIGH.hex().as_str())
        );
        assert!(text.contains("MW shed"));
        assert!(text.contains("2 islands, 1 de-energised · 2 of 46 branches open · 2 out of band"));
        state.bus_number[0] += 1000;
        assert!(check_state(&case, &state).is_err());
    }

    #[test]
    fn large_cases_are_drawn_without_labels() {
        let mut case = case39();
        let layout = Layout::graph(&case, &LayoutOptions::default()).unwrap();
        let d = Diagram {
            case: &case,
            layout: &layout,
            state: None,
            title: "",
            machine_models: None,
        };
        assert!(draw(&d).finish().contains(">39</text>"));
        // The same buses repeated past the threshold (positions shifted).
        let base = case.buses.clone();
        let mut pos = layout.pos.clone();
        for k in 1..4 {
            for (i, b) in base.iter().enumerate() {
                let mut b = b.clone();
                b.number += 1000 * k;
                case.buses.push(b);
                pos.push([layout.pos[i][0] + 20.0 * f64::from(k), layout.pos[i][1]]);
            }
        }
        let big = Layout { pos };
        let d = Diagram {
            case: &case,
            layout: &big,
            state: None,
            title: "",
            machine_models: None,
        };
        let text = draw(&d).finish();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(count(&doc, "circle", "bus"), 156);
        assert!(!text.contains(">39</text>"));
    }
}
