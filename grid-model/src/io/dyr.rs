//! PSS/E DYR dynamic-data files.
//!
//! A record is `IBUS 'MODEL' ID <ICONs> <CONs> /`; it may span lines and ends at `/` (the rest of
//! that line is a comment). `//` starts a comment to the end of the line and lines starting with
//! `@!` are ignored. The model name may be quoted or not. Supported models (see [`MODELS`]) must
//! have their exact number of values and be attached to a generator of the case; other models
//! are kept raw (`supported: false`) and summarised once per name in the warnings.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::ParseError;
use crate::case::Case;

pub use crate::dynamics::registry::MODELS;

/// The `(n_icons, n_cons)` of a supported model (name in upper case).
pub fn model_layout(name: &str) -> Option<(usize, usize)> {
    crate::dynamics::registry::model(name).map(|m| (m.icons, m.cons))
}

/// One DYR record with its raw values.
#[derive(Debug, Clone, PartialEq)]
pub struct DyrRecord {
    /// Bus number (IBUS).
    pub bus: u32,
    /// Model name, upper case.
    pub model: String,
    /// Machine ID, trimmed.
    pub id: String,
    /// ICONs then CONs, as read.
    pub values: Vec<f64>,
    /// File the record was read from.
    pub file: PathBuf,
    /// Line where the record starts (1-based).
    pub line: usize,
    /// Index into `case.generators` of the machine the record belongs to.
    pub generator: Option<usize>,
    /// Whether the model is in [`MODELS`].
    pub supported: bool,
    /// Number of ICONs at the start of `values` (0 for unsupported models).
    pub n_icons: usize,
}

impl DyrRecord {
    /// A [`ParseError`] at this record's line for field `MODEL.field`.
    pub fn error(&self, field: &str, message: impl Into<String>) -> ParseError {
        ParseError {
            file: self.file.clone(),
            line: self.line,
            field: format!("{}.{}", self.model, field),
            message: message.into(),
        }
    }

    /// CON number `i` (0-based, after the ICONs), named `name` in errors.
    pub fn con(&self, i: usize, name: &str) -> Result<f64, ParseError> {
        self.values.get(self.n_icons + i).copied().ok_or_else(|| {
            self.error(
                name,
                format!(
                    "expected a value at CON position {}, the record has {} CONs",
                    i + 1,
                    self.values.len().saturating_sub(self.n_icons)
                ),
            )
        })
    }

    /// ICON number `i` (0-based) as an integer, named `name` in errors.
    pub fn icon(&self, i: usize, name: &str) -> Result<i64, ParseError> {
        let v = self
            .values
            .get(i)
            .copied()
            .filter(|_| i < self.n_icons)
            .ok_or_else(|| self.error(name, format!("expected ICON {}", i + 1)))?;
        if v.fract() != 0.0 || v.abs() > 1.0e15 {
            return Err(self.error(name, format!("expected an integer ICON, found {v}")));
        }
        Ok(v as i64)
    }

    /// The CONs (values after the ICONs).
    pub fn cons(&self) -> &[f64] {
        self.values.get(self.n_icons..).unwrap_or(&[])
    }
}

/// Records of one unsupported model.
#[derive(Debug, Clone, PartialEq)]
pub struct UnsupportedSummary {
    /// Model name, upper case.
    pub model: String,
    /// Number of records.
    pub count: usize,
    /// Lines of those records.
    pub lines: Vec<usize>,
}

/// The contents of a DYR file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DynamicData {
    /// All records in file order (supported and not).
    pub records: Vec<DyrRecord>,
    /// One entry per unsupported model name.
    pub unsupported: Vec<UnsupportedSummary>,
    /// Warnings (one line per unsupported model).
    pub warnings: Vec<String>,
}

impl DynamicData {
    /// Dynamic data holding `records` (in this order), with the summary and one warning per
    /// unsupported model, as the parser makes them.
    pub fn from_records(records: Vec<DyrRecord>) -> DynamicData {
        let mut unsupported: BTreeMap<String, Vec<(usize, PathBuf)>> = BTreeMap::new();
        for r in records.iter().filter(|r| !r.supported) {
            unsupported
                .entry(r.model.clone())
                .or_default()
                .push((r.line, r.file.clone()));
        }
        let mut data = DynamicData {
            records,
            ..Default::default()
        };
        for (model, at) in unsupported {
            let lines: Vec<usize> = at.iter().map(|(l, _)| *l).collect();
            let mut list = lines
                .iter()
                .take(10)
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
                .join(", ");
            if lines.len() > 10 {
                list.push_str(", …");
            }
            let place = if lines.iter().all(|&l| l == 0) {
                format!("from {}", at[0].1.display())
            } else {
                format!("listed in {} lines {list}", at[0].1.display())
            };
            data.warnings.push(format!(
                "{} records of model {model} not supported: {place}",
                lines.len()
            ));
            data.unsupported.push(UnsupportedSummary {
                model,
                count: lines.len(),
                lines,
            });
        }
        data
    }

    /// The records as DYR text, one record a line (`IBUS 'MODEL' ID values /`, the ID quoted when blank or spaced), in record
    /// order; REPCA1's branch circuit (ICON 4) is written quoted, as PSS/E reads it.
    pub fn to_dyr(&self) -> String {
        let mut out = String::new();
        for r in &self.records {
            if r.id.is_empty() || r.id.contains(char::is_whitespace) {
                out.push_str(&format!("{} '{}' '{}'", r.bus, r.model, r.id));
            } else {
                out.push_str(&format!("{} '{}' {}", r.bus, r.model, r.id));
            }
            for (k, v) in r.values.iter().enumerate() {
                if r.model == "REPCA1" && k == 3 {
                    out.push_str(&format!(" '{v}'"));
                } else {
                    out.push_str(&format!(" {v}"));
                }
            }
            out.push_str(" /\n");
        }
        out
    }

    /// Supported records of `model` (upper case).
    pub fn of_model<'a>(&'a self, model: &'a str) -> impl Iterator<Item = &'a DyrRecord> + 'a {
        self.records
            .iter()
            .filter(move |r| r.supported && r.model == model)
    }
}

/// Reads a DYR file against `case` (to attach records to generators).
pub fn read_dyr(path: &Path, case: &Case) -> Result<DynamicData, ParseError> {
    let text = std::fs::read_to_string(path).map_err(|e| ParseError {
        file: path.to_path_buf(),
        line: 0,
        field: "file".into(),
        message: format!("cannot read: {e}"),
    })?;
    parse_dyr(&text, path, case)
}

/// One token with its line.
struct Tok<'a> {
    line: usize,
    text: &'a str,
    quoted: bool,
}

/// Tokens of the whole file; `/` is returned as its own token and ends the line.
fn tokens(text: &str) -> Vec<Tok<'_>> {
    let mut out = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        if raw.trim_start().starts_with("@!") {
            continue;
        }
        let l = raw.find("//").map_or(raw, |k| &raw[..k]);
        let b = l.as_bytes();
        let mut i = 0;
        while i < b.len() {
            match b[i] {
                b' ' | b'\t' | b'\r' | b',' => i += 1,
                b'/' => {
                    out.push(Tok {
                        line,
                        text: "/",
                        quoted: false,
                    });
                    break;
                }
                q @ (b'\'' | b'"') => {
                    let s = i + 1;
                    let e = l[s..].find(q as char).map_or(b.len(), |k| s + k);
                    out.push(Tok {
                        line,
                        text: &l[s..e],
                        quoted: true,
                    });
                    i = e + 1;
                }
                _ => {
                    let s = i;
                    while i < b.len()
                        && !matches!(b[i], b' ' | b'\t' | b'\r' | b',' | b'/' | b'\'' | b'"')
                    {
                        i += 1;
                    }
                    out.push(Tok {
                        line,
                        text: &l[s..i],
                        quoted: false,
                    });
                }
            }
        }
    }
    out
}

fn err(
    file: &Path,
    line: usize,
    field: impl Into<String>,
    message: impl Into<String>,
) -> ParseError {
    ParseError {
        file: file.to_path_buf(),
        line,
        field: field.into(),
        message: message.into(),
    }
}

/// Parses DYR text; `file` names it in messages and in the records.
pub fn parse_dyr(text: &str, file: &Path, case: &Case) -> Result<DynamicData, ParseError> {
    let toks = tokens(text);
    let mut data = DynamicData::default();
    let mut i = 0;
    while i < toks.len() {
        // A stray `/` (empty record) is ignored.
        if toks[i].text == "/" && !toks[i].quoted {
            i += 1;
            continue;
        }
        let end = toks[i..]
            .iter()
            .position(|t| t.text == "/" && !t.quoted)
            .map(|k| i + k)
            .ok_or_else(|| {
                let last = toks.last().map_or(1, |t| t.line);
                err(
                    file,
                    last,
                    "record",
                    format!(
                        "record started on line {} is not terminated by '/'",
                        toks[i].line
                    ),
                )
            })?;
        let rec = record(&toks[i..end], file, case)?;
        data.records.push(rec);
        i = end + 1;
    }
    Ok(DynamicData::from_records(data.records))
}

/// One record from its tokens (without the `/`).
fn record(t: &[Tok], file: &Path, case: &Case) -> Result<DyrRecord, ParseError> {
    let line = t[0].line;
    let bus = t[0]
        .text
        .parse::<i64>()
        .ok()
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| {
            err(
                file,
                line,
                "IBUS",
                format!("expected a bus number, found '{}'", t[0].text),
            )
        })?;
    let model_tok = t
        .get(1)
        .ok_or_else(|| err(file, line, "MODEL", "expected a model name, found '/'"))?;
    if !model_tok.quoted && model_tok.text.parse::<f64>().is_ok() {
        return Err(err(
            file,
            model_tok.line,
            "MODEL",
            format!("expected a model name, found '{}'", model_tok.text),
        ));
    }
    let model = model_tok.text.trim().to_ascii_uppercase();
    let id = t.get(2).map(|x| x.text.trim().to_string()).ok_or_else(|| {
        err(
            file,
            line,
            format!("{model}.ID"),
            "expected a machine ID, found '/'",
        )
    })?;
    let layout = model_layout(&model);
    let mut values = Vec::with_capacity(t.len().saturating_sub(3));
    for v in &t[3..] {
        match v.text.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => values.push(x),
            // REPCA1's quoted circuit ID ICON may be a letter: kept as NaN, checked by the model.
            Err(_) if v.quoted && model == "REPCA1" => values.push(f64::NAN),
            // Unsupported models may carry strings (e.g. USRMDL names): kept out of `values`.
            _ if layout.is_none() => {}
            _ => {
                return Err(err(
                    file,
                    v.line,
                    format!("{model}.CON"),
                    format!("expected a number, found '{}'", v.text),
                ));
            }
        }
    }
    let generator = case.generator_idx(bus, &id);
    let mut rec = DyrRecord {
        bus,
        model: model.clone(),
        id,
        values,
        file: file.to_path_buf(),
        line,
        generator,
        supported: layout.is_some(),
        n_icons: 0,
    };
    if let Some((ni, nc)) = layout {
        rec.n_icons = ni;
        if rec.values.len() != ni + nc {
            return Err(rec.error(
                "values",
                format!(
                    "expected {ni} ICONs and {nc} CONs ({} values), found {}",
                    ni + nc,
                    rec.values.len()
                ),
            ));
        }
        if generator.is_none() {
            return Err(rec.error(
                "ID",
                format!(
                    "expected a generator of the case at bus {bus} with ID '{}'",
                    rec.id
                ),
            ));
        }
    }
    Ok(rec)
}
