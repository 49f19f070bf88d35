//! A small SVG writer (strings, no dependencies) for the pictures the commands draw by hand:
//! network diagrams and sweep maps. Every element can carry a class and a tooltip title.

use std::fmt::Write;
use std::path::Path;

use anyhow::{bail, Context};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// Linear blend towards `other` by `t` in [0, 1].
    pub fn mix(self, other: Rgb, t: f64) -> Rgb {
        let t = t.clamp(0.0, 1.0);
        let f = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
        Rgb(f(self.0, other.0), f(self.1, other.1), f(self.2, other.2))
    }
}

/// Ten distinguishable colours (Tableau 10).
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(148, 103, 189),
    Rgb(23, 190, 207),
    Rgb(188, 189, 34),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(214, 39, 40),
];

/// Escapes text for XML content and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document being written; the shapes are also kept for a PNG rendering.
pub struct Svg {
    body: String,
    width: f64,
    height: f64,
    prims: Vec<Prim>,
}

/// A shape as drawn, for [`Svg::save_png`].
enum Prim {
    Line(Vec<[f64; 2]>, Style),
    Circle([f64; 2], f64, Style),
    Polygon(Vec<[f64; 2]>, Style),
    Text([f64; 2], String, f64, Rgb, Anchor, f64),
}

/// Fill and stroke of a shape.
#[derive(Debug, Clone, Default)]
pub struct Style {
    /// Fill colour (`None`: no fill).
    pub fill: Option<Rgb>,
    /// Stroke colour and width.
    pub stroke: Option<(Rgb, f64)>,
    /// Dash pattern of the stroke, e.g. `"4 3"`.
    pub dash: Option<&'static str>,
    /// Opacity of the whole shape.
    pub opacity: Option<f64>,
}

impl Style {
    /// A filled shape without stroke.
    pub fn fill(c: Rgb) -> Style {
        Style {
            fill: Some(c),
            ..Style::default()
        }
    }

    /// A stroked shape without fill.
    pub fn stroke(c: Rgb, width: f64) -> Style {
        Style {
            stroke: Some((c, width)),
            ..Style::default()
        }
    }

    fn attrs(&self) -> String {
        let mut s = format!(
            " fill=\"{}\"",
            self.fill.map_or("none".to_string(), Rgb::hex)
        );
        if let Some((c, w)) = self.stroke {
            let _ = write!(s, " stroke=\"{}\" stroke-width=\"{}\"", c.hex(), num(w));
        }
        if let Some(d) = self.dash {
            let _ = write!(s, " stroke-dasharray=\"{d}\"");
        }
        if let Some(o) = self.opacity {
            let _ = write!(s, " opacity=\"{}\"", num(o));
        }
        s
    }
}

/// Horizontal anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Left-aligned at the point.
    Start,
    /// Centred on the point.
    Middle,
    /// Right-aligned at the point.
    End,
}

/// A number with at most two decimals (compact output).
fn num(x: f64) -> String {
    let r = (x * 100.0).round() / 100.0;
    if r == r.trunc() {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

/// Optional `class` and tooltip of an element.
#[derive(Debug, Clone, Copy, Default)]
pub struct Meta<'a> {
    /// CSS class.
    pub class: Option<&'a str>,
    /// Tooltip (a `<title>` child).
    pub title: Option<&'a str>,
    /// Extra attributes, written as given (already escaped), e.g. `data-bus="16"`.
    pub extra: Option<&'a str>,
}

impl Meta<'_> {
    fn open(&self) -> String {
        let mut s = String::new();
        if let Some(c) = self.class {
            let _ = write!(s, " class=\"{}\"", escape(c));
        }
        if let Some(e) = self.extra {
            s.push(' ');
            s.push_str(e);
        }
        s
    }

    fn close(&self, tag: &str, out: &mut String) {
        match self.title {
            Some(t) => {
                let _ = writeln!(out, "><title>{}</title></{tag}>", escape(t));
            }
            None => out.push_str("/>\n"),
        }
    }
}

impl Svg {
    /// An empty picture of `width` × `height` pixels on a white background.
    pub fn new(width: f64, height: f64) -> Svg {
        let mut s = Svg {
            body: String::new(),
            width,
            height,
            prims: Vec::new(),
        };
        s.rect(
            [0.0, 0.0],
            [width, height],
            &Style::fill(Rgb(255, 255, 255)),
            Meta::default(),
        );
        s
    }

    /// A straight line.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], style: &Style, meta: Meta) {
        let _ = write!(
            self.body,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"{}{}",
            num(a[0]),
            num(a[1]),
            num(b[0]),
            num(b[1]),
            style.attrs(),
            meta.open()
        );
        meta.close("line", &mut self.body);
        self.prims.push(Prim::Line(vec![a, b], style.clone()));
    }

    /// A circle.
    pub fn circle(&mut self, c: [f64; 2], r: f64, style: &Style, meta: Meta) {
        let _ = write!(
            self.body,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"{}{}",
            num(c[0]),
            num(c[1]),
            num(r),
            style.attrs(),
            meta.open()
        );
        meta.close("circle", &mut self.body);
        self.prims.push(Prim::Circle(c, r, style.clone()));
    }

    /// An axis-aligned rectangle from `at` (top left) of size `wh`.
    pub fn rect(&mut self, at: [f64; 2], wh: [f64; 2], style: &Style, meta: Meta) {
        let _ = write!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"{}{}",
            num(at[0]),
            num(at[1]),
            num(wh[0]),
            num(wh[1]),
            style.attrs(),
            meta.open()
        );
        meta.close("rect", &mut self.body);
        let [x, y, w, h] = [at[0], at[1], wh[0], wh[1]];
        let corners = vec![[x, y], [x + w, y], [x + w, y + h], [x, y + h]];
        self.prims.push(Prim::Polygon(corners, style.clone()));
    }

    /// A closed polygon.
    pub fn polygon(&mut self, pts: &[[f64; 2]], style: &Style, meta: Meta) {
        let _ = write!(
            self.body,
            "<polygon points=\"{}\"{}{}",
            points(pts),
            style.attrs(),
            meta.open()
        );
        meta.close("polygon", &mut self.body);
        self.prims.push(Prim::Polygon(pts.to_vec(), style.clone()));
    }

    /// A text at `at` (baseline), `size` px.
    pub fn text(&mut self, at: [f64; 2], text: &str, size: f64, color: Rgb, anchor: Anchor) {
        self.text_rotated(at, text, size, color, anchor, 0.0);
    }

    /// A text rotated by `deg` degrees about its anchor point.
    pub fn text_rotated(
        &mut self,
        at: [f64; 2],
        text: &str,
        size: f64,
        color: Rgb,
        anchor: Anchor,
        deg: f64,
    ) {
        let a = match anchor {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let rot = if deg == 0.0 {
            String::new()
        } else {
            format!(
                " transform=\"rotate({} {} {})\"",
                num(deg),
                num(at[0]),
                num(at[1])
            )
        };
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{}\" text-anchor=\"{a}\"{rot}>{}</text>",
            num(at[0]),
            num(at[1]),
            num(size),
            color.hex(),
            escape(text)
        );
        self.prims
            .push(Prim::Text(at, text.to_string(), size, color, anchor, deg));
    }

    /// Writes the picture as SVG or PNG, chosen by the extension of `path`.
    pub fn save(self, path: &Path) -> anyhow::Result<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => std::fs::write(path, self.finish())
                .with_context(|| format!("writing {}", path.display())),
            Some("png") => self.save_png(path),
            _ => bail!("{}: a picture must end in .svg or .png", path.display()),
        }
    }

    /// Renders the shapes to a PNG with plotters and the embedded font.
    pub fn save_png(&self, path: &Path) -> anyhow::Result<()> {
        crate::plot::register_font();
        let size = (self.width.ceil() as u32, self.height.ceil() as u32);
        let root = BitMapBackend::new(path, size).into_drawing_area();
        self.render(&root)
            .and_then(|()| root.present().map_err(Into::into))
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("drawing {}", path.display()))
    }

    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), crate::plot::PlotError>
    where
        DB::ErrorType: 'static,
    {
        let px = |p: [f64; 2]| (p[0].round() as i32, p[1].round() as i32);
        let colour = |c: Rgb, o: Option<f64>| RGBColor(c.0, c.1, c.2).mix(o.unwrap_or(1.0));
        for prim in &self.prims {
            match prim {
                Prim::Line(pts, st) => {
                    let Some((c, w)) = st.stroke else { continue };
                    let style = colour(c, st.opacity).stroke_width(w.round().max(1.0) as u32);
                    let segments = match st.dash {
                        Some(_) => dashes(pts, 4.0 * w.max(1.0), 3.0 * w.max(1.0)),
                        None => vec![pts.clone()],
                    };
                    for seg in segments {
                        root.draw(&PathElement::new(
                            seg.into_iter().map(px).collect::<Vec<_>>(),
                            style,
                        ))?;
                    }
                }
                Prim::Circle(c, r, st) => {
                    let r = r.round().max(1.0) as i32;
                    if let Some(f) = st.fill {
                        root.draw(&Circle::new(px(*c), r, colour(f, st.opacity).filled()))?;
                    }
                    if let Some((s, w)) = st.stroke {
                        let style = colour(s, st.opacity).stroke_width(w.round().max(1.0) as u32);
                        root.draw(&Circle::new(px(*c), r, style))?;
                    }
                }
                Prim::Polygon(pts, st) => {
                    let ps: Vec<(i32, i32)> = pts.iter().copied().map(px).collect();
                    if let Some(f) = st.fill {
                        root.draw(&Polygon::new(ps.clone(), colour(f, st.opacity).filled()))?;
                    }
                    if let Some((s, w)) = st.stroke {
                        let mut ring = ps.clone();
                        ring.extend(ps.first().copied());
                        let style = colour(s, st.opacity).stroke_width(w.round().max(1.0) as u32);
                        root.draw(&PathElement::new(ring, style))?;
                    }
                }
                Prim::Text(at, text, size, c, anchor, deg) => {
                    let h = match anchor {
                        Anchor::Start => HPos::Left,
                        Anchor::Middle => HPos::Center,
                        Anchor::End => HPos::Right,
                    };
                    let mut font = ("sans-serif", *size).into_font().color(&colour(*c, None));
                    if (*deg + 90.0).abs() < 1e-9 {
                        font = font.transform(FontTransform::Rotate270);
                    }
                    let style = font.pos(Pos::new(h, VPos::Bottom));
                    root.draw(&Text::new(text.clone(), px(*at), style))?;
                }
            }
        }
        Ok(())
    }

    /// The document.
    pub fn finish(self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
             font-family=\"DejaVu Sans, Verdana, sans-serif\">\n{}</svg>\n",
            self.body,
            w = num(self.width),
            h = num(self.height),
        )
    }
}

fn points(pts: &[[f64; 2]]) -> String {
    pts.iter()
        .map(|p| format!("{},{}", num(p[0]), num(p[1])))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Splits a polyline into dash segments of length `on` separated by gaps of `off`.
fn dashes(pts: &[[f64; 2]], on: f64, off: f64) -> Vec<Vec<[f64; 2]>> {
    let mut out = Vec::new();
    let (mut drawing, mut left) = (true, on);
    let mut cur: Vec<[f64; 2]> = pts.first().map(|p| vec![*p]).unwrap_or_default();
    for w in pts.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut len = (b[0] - a[0]).hypot(b[1] - a[1]);
        while len > 1e-9 {
            let step = left.min(len);
            let t = step / len;
            let p = [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
            if drawing {
                cur.push(p);
            }
            left -= step;
            len -= step;
            a = p;
            if left <= 1e-9 {
                if drawing {
                    out.push(std::mem::take(&mut cur));
                } else {
                    cur = vec![p];
                }
                drawing = !drawing;
                left = if drawing { on } else { off };
            }
        }
    }
    if drawing && cur.len() > 1 {
        out.push(cur);
    }
    out
}
