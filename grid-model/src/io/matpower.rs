//! MATPOWER version-2 case files (`.m`).
//!
//! Reads `mpc.baseMVA`, `mpc.bus`, `mpc.gen`, `mpc.branch` and (if present) `mpc.bus_name`;
//! `mpc.version` and `mpc.gencost` are ignored and any other `mpc.*` field is skipped with a
//! warning in [`Case::warnings`]. The lexer understands `%` comments, `...` continuations,
//! rows ended by `;` or a newline, matrices spanning lines, numbers such as `1e-3` and `Inf`.
//!
//! Conventions: powers in MW/MVAr are divided by `baseMVA`; a nonzero Pd/Qd becomes a
//! constant-power [`Load`] with id `"1"`; a nonzero Gs/Bs becomes a [`Shunt`]; a branch with
//! TAP 0 gets tap 1.0, and a nonzero tap or shift makes it a [`BranchKind::Transformer`];
//! bus type 4 is [`BusType::Isolated`]; several generators at one bus get ids "1", "2", ….
//! Non-physical values: `Inf` only in limit columns, MBASE 0 is baseMVA and negative an
//! error, a generator on a type-4 bus is out of service and a branch with R = X = 0 (which
//! MATPOWER cannot build a Ybus for) becomes a jumper of X = [`THRSHZ`] (both with a
//! warning). A small nonzero impedance is kept as given, as MATPOWER does: PSS/E's
//! THRSHZ rule for |X| < 1e-4 applies to RAW files only (case_ACTIVSg10k's 10193–10195
//! has R = 0, X = 1e-5; raising it to 1e-4 moved Vm by 2.8e-5 pu against PYPOWER).

use std::collections::HashMap;
use std::path::Path;

use super::{zero_impedance_warning, ParseError, THRSHZ};
use crate::case::{Area, Branch, BranchKind, Bus, BusType, Case, Generator, Load, Shunt};
use crate::fasthash::IntMap;

/// Reads a MATPOWER `.m` case file.
pub fn read_matpower(path: impl AsRef<Path>) -> Result<Case, ParseError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| ParseError {
        file: path.to_path_buf(),
        line: 0,
        field: "file".into(),
        message: e.to_string(),
    })?;
    let mut case = parse_matpower(&text, path)?;
    case.source = Some(path.to_path_buf());
    Ok(case)
}

/// Parses the text of a MATPOWER `.m` case; `file` is used in error messages and for the case name.
pub fn parse_matpower(text: &str, file: &Path) -> Result<Case, ParseError> {
    if u32::try_from(text.len()).is_err() {
        return Err(err(file, 0, "file", "larger than 4 GiB"));
    }
    let mut lexer = Lexer::new(text, file);
    let fields = collect_fields(&mut lexer, file)?;
    build_case(&fields, file)
}

// ---------------------------------------------------------------------------
// Lexer

#[derive(Debug, Clone, Copy, PartialEq)]
enum Tok<'a> {
    Word(&'a str),
    Str(&'a str),
    Eq,
    Open(char),
    Close(char),
    Semi,
    Comma,
    Newline,
}

#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    tok: Tok<'a>,
    line: usize,
}

fn err(file: &Path, line: usize, field: &str, message: impl Into<String>) -> ParseError {
    ParseError {
        file: file.to_path_buf(),
        line,
        field: field.to_string(),
        message: message.into(),
    }
}

/// Bytes that make up a word (a number or a name): one table look-up per byte.
const WORD: [bool; 256] = {
    let mut t = [false; 256];
    let mut c = 0;
    while c < 256 {
        let b = c as u8;
        t[c] = b.is_ascii_alphanumeric() || matches!(b, b'_' | b'.' | b'+' | b'-');
        c += 1;
    }
    t
};

fn is_word_char(c: u8) -> bool {
    WORD[c as usize]
}

/// Tokens on demand, with two tokens of look-ahead: the tables are read straight from the
/// text, without a token vector.
struct Lexer<'a, 'f> {
    text: &'a str,
    file: &'f Path,
    i: usize,
    line: usize,
    ahead: [Option<Token<'a>>; 2],
    n_ahead: usize,
}

impl<'a, 'f> Lexer<'a, 'f> {
    fn new(text: &'a str, file: &'f Path) -> Self {
        Lexer {
            text,
            file,
            i: 0,
            line: 1,
            ahead: [None, None],
            n_ahead: 0,
        }
    }

    /// The `k`-th token ahead (`k` < 2) without consuming it.
    fn peek(&mut self, k: usize) -> Result<Option<Token<'a>>, ParseError> {
        while self.n_ahead <= k {
            let t = self.scan()?;
            self.ahead[self.n_ahead] = t;
            self.n_ahead += 1;
            if t.is_none() {
                break;
            }
        }
        Ok(if k < self.n_ahead {
            self.ahead[k]
        } else {
            None
        })
    }

    /// The next token, consumed.
    fn next(&mut self) -> Result<Option<Token<'a>>, ParseError> {
        if self.n_ahead > 0 {
            let t = self.ahead[0];
            self.ahead[0] = self.ahead[1].take();
            self.n_ahead -= 1;
            return Ok(t);
        }
        self.scan()
    }

    /// The line of the last token read (for an error at the end of the file).
    fn line(&self) -> usize {
        self.line
    }

    /// Reads a matrix body, after its `[`, through its `]` into `m`. Words, blanks, `;`,
    /// `,` and newlines are read straight from the bytes (the tokens [`Lexer::scan`] would
    /// give, without building them); anything else goes through `scan`. Returns `false`
    /// at the end of the text without a `]`.
    fn matrix_body(
        &mut self,
        m: &mut Matrix<'a>,
        file: &Path,
        name: &str,
    ) -> Result<bool, ParseError> {
        let text = self.text;
        let bytes = text.as_bytes();
        let mut start = m.cells.len();
        loop {
            if self.n_ahead == 0 {
                let mut i = self.i;
                while let Some(&c) = bytes.get(i) {
                    if matches!(c, b' ' | b'\t' | b'\r' | b',') {
                        i += 1;
                    } else if is_word_char(c) && !(c == b'.' && bytes[i..].starts_with(b"...")) {
                        let s = i;
                        // A number read straight away, when it is the whole word.
                        let (mut val, mut read) = (f64::NAN, false);
                        if let Some((v, n)) = super::number::fast_prefix(&bytes[s..]) {
                            let j = s + n;
                            // Usually a separator follows; anything else is checked in
                            // full: the number must be the whole word, and a trailing `.`
                            // that begins a `...` is not the number's.
                            let clean = match bytes.get(j) {
                                None | Some(b' ' | b'\t' | b';' | b'\n' | b'\r' | b',' | b']') => {
                                    true
                                }
                                Some(&d) => {
                                    (!is_word_char(d) || bytes[j..].starts_with(b"..."))
                                        && !(bytes[j - 1] == b'.' && bytes[j..].starts_with(b".."))
                                }
                            };
                            if clean {
                                (val, read) = (v, true);
                                i = j;
                            }
                        }
                        // Branching on `read`, not on the value, does not wait for it.
                        if !read {
                            i += 1;
                            while i < bytes.len() && is_word_char(bytes[i]) {
                                if bytes[i] == b'.' && bytes[i..].starts_with(b"...") {
                                    break;
                                }
                                i += 1;
                            }
                        }
                        m.push(s, i - s, val, self.line);
                    } else if c == b'\n' || c == b';' {
                        m.end_row(&mut start);
                        if c == b'\n' {
                            self.line += 1;
                        }
                        i += 1;
                    } else if c == b']' {
                        self.i = i + 1;
                        m.end_row(&mut start);
                        return Ok(true);
                    } else {
                        break;
                    }
                }
                self.i = i;
            }
            let Some(t) = self.next()? else {
                return Ok(false);
            };
            match t.tok {
                Tok::Close(']') => {
                    m.end_row(&mut start);
                    return Ok(true);
                }
                Tok::Semi | Tok::Newline => m.end_row(&mut start),
                Tok::Comma => {}
                Tok::Word(w) | Tok::Str(w) => {
                    // Tokens are slices of `text`: their offset is the pointer difference.
                    let off = w.as_ptr() as usize - text.as_ptr() as usize;
                    m.push(off, w.len(), f64::NAN, t.line);
                }
                Tok::Eq | Tok::Open(_) | Tok::Close(_) => {
                    return Err(err(
                        file,
                        t.line,
                        name,
                        "unexpected symbol inside a matrix (expected numbers, `;` or `]`)",
                    ));
                }
            }
        }
    }

    fn scan(&mut self) -> Result<Option<Token<'a>>, ParseError> {
        let (text, bytes) = (self.text, self.text.as_bytes());
        let mut i = self.i;
        let line = &mut self.line;
        let tok = loop {
            let Some(&c) = bytes.get(i) else {
                self.i = i;
                return Ok(None);
            };
            match c {
                b'\n' => {
                    let t = Token {
                        tok: Tok::Newline,
                        line: *line,
                    };
                    *line += 1;
                    i += 1;
                    break t;
                }
                b' ' | b'\t' | b'\r' => {
                    i += 1;
                    while let Some(b' ' | b'\t' | b'\r') = bytes.get(i) {
                        i += 1;
                    }
                }
                b'%' => {
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                }
                b'.' if bytes[i..].starts_with(b"...") => {
                    // Continuation: drop the rest of the line and its newline.
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                    if i < bytes.len() {
                        *line += 1;
                        i += 1;
                    }
                }
                b'=' | b'[' | b'{' | b'(' | b']' | b'}' | b')' | b';' | b',' => {
                    let tok = match c {
                        b'=' => Tok::Eq,
                        b'[' | b'{' | b'(' => Tok::Open(c as char),
                        b']' | b'}' | b')' => Tok::Close(c as char),
                        b';' => Tok::Semi,
                        _ => Tok::Comma,
                    };
                    i += 1;
                    break Token { tok, line: *line };
                }
                b'\'' | b'"' => {
                    let start = i + 1;
                    let mut j = start;
                    while j < bytes.len() && bytes[j] != c && bytes[j] != b'\n' {
                        j += 1;
                    }
                    if j >= bytes.len() || bytes[j] != c {
                        return Err(err(self.file, *line, "string", "unterminated string"));
                    }
                    i = j + 1;
                    break Token {
                        tok: Tok::Str(&text[start..j]),
                        line: *line,
                    };
                }
                _ if is_word_char(c) => {
                    let start = i;
                    while i < bytes.len() && is_word_char(bytes[i]) {
                        // `1e-3` and `-2` are one word; a `...` continuation ends it.
                        if bytes[i] == b'.' && bytes[i..].starts_with(b"...") {
                            break;
                        }
                        i += 1;
                    }
                    break Token {
                        tok: Tok::Word(&text[start..i]),
                        line: *line,
                    };
                }
                _ => {
                    // Anything else (operators in code we skip) becomes its own word.
                    let ch_len = text[i..].chars().next().map_or(1, char::len_utf8);
                    let t = Token {
                        tok: Tok::Word(&text[i..i + ch_len]),
                        line: *line,
                    };
                    i += ch_len;
                    break t;
                }
            }
        };
        self.i = i;
        Ok(Some(tok))
    }
}

// ---------------------------------------------------------------------------
// Statements `mpc.NAME = value;`

/// A scalar value or a matrix cell: its text and line.
#[derive(Debug, Clone, Copy)]
struct Cell<'a> {
    text: &'a str,
    line: usize,
}

/// A matrix cell as stored: its bytes in the text (offset, length; the text is at most
/// 4 GiB) and its value when the lexer read it as a plain decimal (NaN otherwise). Its
/// line is not stored: it is its row's line plus the newlines (continuations) between the
/// row's first cell and it, counted only for an error.
#[derive(Debug, Clone, Copy)]
struct MCell {
    off: u32,
    len: u32,
    val: f64,
}

/// A matrix: every cell in one vector, each row a range of it (no vector per row).
#[derive(Debug, Clone)]
struct Matrix<'a> {
    text: &'a str,
    cells: Vec<MCell>,
    /// End (exclusive) of each row in `cells`; rows are never empty.
    ends: Vec<usize>,
    /// Line of each row's first cell.
    lines: Vec<usize>,
}

impl<'a> Matrix<'a> {
    fn new(text: &'a str) -> Self {
        Matrix {
            text,
            cells: Vec::new(),
            ends: Vec::new(),
            lines: Vec::new(),
        }
    }

    /// Appends the cell `text[off..off + len]` on `line` (offsets fit: the text is < 4 GiB).
    fn push(&mut self, off: usize, len: usize, val: f64, line: usize) {
        if self.lines.len() == self.ends.len() {
            self.lines.push(line);
        }
        self.cells.push(MCell {
            off: off as u32,
            len: len as u32,
            val,
        });
    }

    /// Closes the row that began at `*start` if it has cells; the next row begins here.
    fn end_row(&mut self, start: &mut usize) {
        if self.cells.len() > *start {
            self.ends.push(self.cells.len());
            *start = self.cells.len();
        }
    }

    fn n_rows(&self) -> usize {
        self.ends.len()
    }

    fn rows(&self) -> impl Iterator<Item = Row<'_, 'a>> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts
            .zip(&self.ends)
            .zip(&self.lines)
            .map(|((s, &e), &line)| Row {
                line,
                text: self.text,
                cells: &self.cells[s..e],
            })
    }
}

/// A matrix row, with the line of its first cell.
#[derive(Debug, Clone, Copy)]
struct Row<'m, 'a> {
    line: usize,
    text: &'a str,
    cells: &'m [MCell],
}

impl<'a> Row<'_, 'a> {
    fn len(&self) -> usize {
        self.cells.len()
    }

    /// Cell `col` with its text and line.
    fn cell(&self, col: usize) -> Cell<'a> {
        let c = self.cells[col];
        let (first, off) = (self.cells[0].off as usize, c.off as usize);
        let newlines = self.text.as_bytes()[first..off]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        Cell {
            text: &self.text[off..off + c.len as usize],
            line: self.line + newlines,
        }
    }
}

#[derive(Debug, Clone)]
enum Value<'a> {
    Scalar(Cell<'a>),
    Matrix(Matrix<'a>),
    Cells(Vec<&'a str>),
    Other,
}

#[derive(Debug)]
struct Field<'a> {
    line: usize,
    value: Value<'a>,
}

type Fields<'a> = HashMap<&'a str, Field<'a>>;

fn collect_fields<'a>(lx: &mut Lexer<'a, '_>, file: &Path) -> Result<Fields<'a>, ParseError> {
    let mut fields = HashMap::new();
    while let Some(first) = lx.peek(0)? {
        // Statement start: `mpc.NAME =`.
        let stmt = match (first.tok, lx.peek(1)?.map(|t| t.tok)) {
            (Tok::Word(w), Some(Tok::Eq)) if w.starts_with("mpc.") => Some(&w[4..]),
            _ => None,
        };
        let Some(name) = stmt else {
            skip_statement(lx)?;
            continue;
        };
        lx.next()?;
        lx.next()?;
        let value = parse_value(lx, file, name)?;
        fields.insert(
            name,
            Field {
                line: first.line,
                value,
            },
        );
    }
    Ok(fields)
}

/// Skips to just after the end of the current statement (`;` or newline at depth 0).
fn skip_statement(lx: &mut Lexer<'_, '_>) -> Result<(), ParseError> {
    let mut depth = 0usize;
    while let Some(t) = lx.next()? {
        match t.tok {
            Tok::Open(_) => depth += 1,
            Tok::Close(_) => depth = depth.saturating_sub(1),
            Tok::Semi | Tok::Newline if depth == 0 => return Ok(()),
            _ => {}
        }
    }
    Ok(())
}

fn parse_value<'a>(
    lx: &mut Lexer<'a, '_>,
    file: &Path,
    name: &str,
) -> Result<Value<'a>, ParseError> {
    let Some(first) = lx.peek(0)? else {
        return Err(err(file, lx.line(), name, "expected a value after `=`"));
    };
    match first.tok {
        Tok::Open('[') => {
            lx.next()?;
            parse_matrix(lx, file, name, first.line)
        }
        Tok::Open('{') => {
            lx.next()?;
            parse_cells(lx, file, name, first.line)
        }
        Tok::Word(w)
            if matches!(
                lx.peek(1)?.map(|t| t.tok),
                Some(Tok::Semi | Tok::Newline) | None
            ) =>
        {
            lx.next()?;
            skip_statement(lx)?;
            Ok(Value::Scalar(Cell {
                text: w,
                line: first.line,
            }))
        }
        _ => {
            skip_statement(lx)?;
            Ok(Value::Other)
        }
    }
}

fn parse_matrix<'a>(
    lx: &mut Lexer<'a, '_>,
    file: &Path,
    name: &str,
    open_line: usize,
) -> Result<Value<'a>, ParseError> {
    let mut m = Matrix::new(lx.text);
    if lx.matrix_body(&mut m, file, name)? {
        skip_statement(lx)?;
        return Ok(Value::Matrix(m));
    }
    Err(err(
        file,
        open_line,
        name,
        "matrix `[` is never closed by `]`",
    ))
}

fn parse_cells<'a>(
    lx: &mut Lexer<'a, '_>,
    file: &Path,
    name: &str,
    open_line: usize,
) -> Result<Value<'a>, ParseError> {
    let mut cells = Vec::new();
    let mut depth = 0usize;
    while let Some(t) = lx.next()? {
        match t.tok {
            Tok::Close('}') if depth == 0 => {
                skip_statement(lx)?;
                return Ok(Value::Cells(cells));
            }
            Tok::Open(_) => depth += 1,
            Tok::Close(_) => depth = depth.saturating_sub(1),
            Tok::Str(s) if depth == 0 => cells.push(s),
            _ => {}
        }
    }
    Err(err(
        file,
        open_line,
        name,
        "cell array `{` is never closed by `}`",
    ))
}

// ---------------------------------------------------------------------------
// Interpretation

const BUS_COLS: [&str; 13] = [
    "BUS_I", "BUS_TYPE", "PD", "QD", "GS", "BS", "BUS_AREA", "VM", "VA", "BASE_KV", "ZONE", "VMAX",
    "VMIN",
];
const GEN_COLS: [&str; 10] = [
    "GEN_BUS",
    "PG",
    "QG",
    "QMAX",
    "QMIN",
    "VG",
    "MBASE",
    "GEN_STATUS",
    "PMAX",
    "PMIN",
];
const BRANCH_COLS: [&str; 11] = [
    "F_BUS",
    "T_BUS",
    "BR_R",
    "BR_X",
    "BR_B",
    "RATE_A",
    "RATE_B",
    "RATE_C",
    "TAP",
    "SHIFT",
    "BR_STATUS",
];

/// Typed access to the cells of one row, with errors naming table, column and line.
struct RowReader<'r, 'a> {
    file: &'r Path,
    table: &'static str,
    cols: &'static [&'static str],
    row: Row<'r, 'a>,
}

impl RowReader<'_, '_> {
    // Each accessor returns the value the lexer read straight away when it is one; the
    // rest (a cell lexed as text, a bad value) goes to an out-of-line `*_slow`.

    #[inline]
    fn num(&self, col: usize) -> Result<f64, ParseError> {
        let val = self.row.cells[col].val;
        if !val.is_nan() {
            return Ok(val);
        }
        self.num_slow(col)
    }

    #[cold]
    #[inline(never)]
    fn num_slow(&self, col: usize) -> Result<f64, ParseError> {
        let cell = self.row.cell(col);
        parse_number(cell.text).ok_or_else(|| {
            err(
                self.file,
                cell.line,
                &format!("{}.{}", self.table, self.cols[col]),
                format!("expected a number, found `{}`", cell.text),
            )
        })
    }

    /// A number that must be finite: `Inf` is accepted only for limits (QMAX, PMAX, RATE_A, …).
    #[inline]
    fn fin(&self, col: usize) -> Result<f64, ParseError> {
        let val = self.row.cells[col].val;
        if val.is_finite() {
            return Ok(val);
        }
        self.fin_slow(col)
    }

    #[cold]
    #[inline(never)]
    fn fin_slow(&self, col: usize) -> Result<f64, ParseError> {
        let v = self.num(col)?;
        if v.is_finite() {
            return Ok(v);
        }
        let field = format!("{}.{}", self.table, self.cols[col]);
        Err(err(
            self.file,
            self.row.cell(col).line,
            &field,
            format!(
                "expected a finite number, found `{}`",
                self.row.cell(col).text
            ),
        ))
    }

    #[inline]
    fn int(&self, col: usize) -> Result<i64, ParseError> {
        let v = self.row.cells[col].val;
        // NaN and ±Inf fail the bound and take the slow path. Within it, the integral
        // test by a round trip through i64 (`fract` is a libm call without SSE4.1).
        if v.abs() <= 4.0e9 && (v as i64) as f64 == v {
            return Ok(v as i64);
        }
        self.int_slow(col)
    }

    #[cold]
    #[inline(never)]
    fn int_slow(&self, col: usize) -> Result<i64, ParseError> {
        let v = self.num(col)?;
        if v.fract() != 0.0 || !v.is_finite() || v.abs() > 4.0e9 {
            let field = format!("{}.{}", self.table, self.cols[col]);
            return Err(err(
                self.file,
                self.row.cell(col).line,
                &field,
                format!("expected an integer, found `{}`", self.row.cell(col).text),
            ));
        }
        Ok(v as i64)
    }

    #[inline]
    fn bus_number(&self, col: usize) -> Result<u32, ParseError> {
        let v = self.int(col)?;
        match u32::try_from(v) {
            Ok(n) if n > 0 => Ok(n),
            _ => Err(self.bus_number_error(col, v)),
        }
    }

    #[cold]
    #[inline(never)]
    fn bus_number_error(&self, col: usize, v: i64) -> ParseError {
        let field = format!("{}.{}", self.table, self.cols[col]);
        err(
            self.file,
            self.row.cell(col).line,
            &field,
            format!("expected a positive bus number, found {v}"),
        )
    }

    #[inline]
    fn status(&self, col: usize) -> Result<bool, ParseError> {
        Ok(self.num(col)? > 0.0)
    }
}

fn parse_number(s: &str) -> Option<f64> {
    if let Some(v) = super::number::fast_f64(s) {
        return Some(v);
    }
    match s {
        "Inf" | "inf" | "+Inf" => Some(f64::INFINITY),
        "-Inf" | "-inf" => Some(f64::NEG_INFINITY),
        _ => {
            let v: f64 = s.parse().ok()?;
            // Rust also accepts "nan" / "infinity": only plain numbers here.
            (v.is_finite()).then_some(v)
        }
    }
}

fn matrix<'f, 'a>(
    fields: &'f Fields<'a>,
    name: &'static str,
    cols: &'static [&'static str],
    file: &Path,
) -> Result<&'f Matrix<'a>, ParseError> {
    let field = fields
        .get(name)
        .ok_or_else(|| err(file, 0, &format!("mpc.{name}"), "missing"))?;
    let Value::Matrix(rows) = &field.value else {
        return Err(err(
            file,
            field.line,
            &format!("mpc.{name}"),
            "expected a matrix `[ … ]`",
        ));
    };
    for row in rows.rows() {
        if row.len() < cols.len() {
            let col = cols[row.len()];
            return Err(err(
                file,
                row.line,
                &format!("{name}.{col}"),
                format!(
                    "row has {} columns, at least {} needed (column {} `{col}` missing)",
                    row.len(),
                    cols.len(),
                    row.len() + 1
                ),
            ));
        }
    }
    Ok(rows)
}

fn case_name(file: &Path) -> String {
    file.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn build_case(fields: &Fields<'_>, file: &Path) -> Result<Case, ParseError> {
    let base = match fields.get("baseMVA") {
        Some(Field {
            value: Value::Scalar(c),
            ..
        }) => parse_number(c.text)
            .filter(|v| *v > 0.0)
            .ok_or_else(|| err(file, c.line, "mpc.baseMVA", "expected a positive number"))?,
        Some(f) => return Err(err(file, f.line, "mpc.baseMVA", "expected a number")),
        None => return Err(err(file, 0, "mpc.baseMVA", "missing")),
    };
    let mut case = Case::new(case_name(file), base);
    let mut names: Vec<&str> = fields.keys().copied().collect();
    names.sort_by_key(|n| fields[n].line);
    for name in names {
        if !matches!(
            name,
            "baseMVA" | "bus" | "gen" | "branch" | "bus_name" | "version" | "gencost"
        ) {
            case.warnings.push(format!(
                "{}:{}: mpc.{name} skipped (not used by gridswitch)",
                file.display(),
                fields[name].line
            ));
        }
    }
    if let Some(Field {
        value: Value::Scalar(c),
        line,
    }) = fields.get("version")
    {
        if c.text != "2" {
            case.warnings.push(format!(
                "{}:{line}: mpc.version is '{}', read as version 2",
                file.display(),
                c.text
            ));
        }
    }
    read_buses(&mut case, fields, file)?;
    // One bus index for both tables: neither adds a bus.
    let buses = BusLookup::of(&case);
    read_gens(&mut case, &buses, fields, file)?;
    read_branches(&mut case, &buses, fields, file)?;
    read_bus_names(&mut case, fields, file);
    Ok(case)
}

fn read_buses(case: &mut Case, fields: &Fields<'_>, file: &Path) -> Result<(), ParseError> {
    let rows = matrix(fields, "bus", &BUS_COLS, file)?;
    let base = case.base_mva;
    let mut areas: Vec<u32> = Vec::new();
    case.reserve_buses(rows.n_rows());
    for row in rows.rows() {
        let r = RowReader {
            file,
            table: "bus",
            cols: &BUS_COLS,
            row,
        };
        let number = r.bus_number(0)?;
        if case.bus_idx(number).is_some() {
            return Err(err(
                file,
                row.line,
                "bus.BUS_I",
                format!("duplicate bus {number}"),
            ));
        }
        let kind = match r.int(1)? {
            1 => BusType::Pq,
            2 => BusType::Pv,
            3 => BusType::Slack,
            4 => BusType::Isolated,
            t => {
                return Err(err(
                    file,
                    row.cell(1).line,
                    "bus.BUS_TYPE",
                    format!("expected 1, 2, 3 or 4, found {t}"),
                ))
            }
        };
        let area = u32::try_from(r.int(6)?).unwrap_or(0);
        let idx = case.push_bus(Bus {
            number,
            name: String::new(),
            kind,
            base_kv: r.fin(9)?,
            vm: r.fin(7)?,
            va_deg: r.fin(8)?,
            area,
            zone: u32::try_from(r.int(10)?).unwrap_or(0),
            vmax: r.num(11)?,
            vmin: r.num(12)?,
        });
        let (pd, qd, gs, bs) = (r.fin(2)?, r.fin(3)?, r.fin(4)?, r.fin(5)?);
        if pd != 0.0 || qd != 0.0 {
            case.loads.push(Load {
                bus: idx,
                id: "1".into(),
                in_service: true,
                p: pd / base,
                q: qd / base,
                ip: 0.0,
                iq: 0.0,
                yp: 0.0,
                yq: 0.0,
            });
        }
        if gs != 0.0 || bs != 0.0 {
            case.shunts.push(Shunt {
                bus: idx,
                id: "1".into(),
                in_service: true,
                g: gs / base,
                b: bs / base,
            });
        }
        if !areas.contains(&area) {
            areas.push(area);
        }
    }
    areas.sort_unstable();
    case.areas = areas
        .into_iter()
        .map(|number| Area {
            number,
            name: String::new(),
        })
        .collect();
    Ok(())
}

/// Bus number → index for the gen and branch tables: a direct table when the numbers are
/// dense (at most four slots per bus), else the case's map.
struct BusLookup {
    /// Index by number (`u32::MAX`: no such bus); empty for the case's map.
    table: Vec<u32>,
}

impl BusLookup {
    fn of(case: &Case) -> Self {
        let max = case
            .buses
            .iter()
            .map(|b| b.number as usize)
            .max()
            .unwrap_or(0);
        let mut table = Vec::new();
        if max <= 4 * case.buses.len() + 64 {
            table = vec![u32::MAX; max + 1];
            for (i, b) in case.buses.iter().enumerate() {
                // In range: fewer buses than bytes of text (< 4 GiB).
                table[b.number as usize] = i as u32;
            }
        }
        BusLookup { table }
    }

    fn get(&self, case: &Case, number: u32) -> Option<usize> {
        if self.table.is_empty() {
            return case.bus_idx(number);
        }
        match self.table.get(number as usize) {
            Some(&i) if i != u32::MAX => Some(i as usize),
            _ => None,
        }
    }
}

fn lookup_bus(
    case: &Case,
    buses: &BusLookup,
    r: &RowReader<'_, '_>,
    col: usize,
) -> Result<usize, ParseError> {
    let number = r.bus_number(col)?;
    buses.get(case, number).ok_or_else(|| {
        err(
            r.file,
            r.row.cell(col).line,
            &format!("{}.{}", r.table, r.cols[col]),
            format!("unknown bus {number}"),
        )
    })
}

fn read_gens(
    case: &mut Case,
    buses: &BusLookup,
    fields: &Fields<'_>,
    file: &Path,
) -> Result<(), ParseError> {
    let rows = matrix(fields, "gen", &GEN_COLS, file)?;
    let base = case.base_mva;
    // Machines seen so far at each bus (index).
    let mut per_bus = vec![0usize; case.buses.len()];
    let mut dead = Vec::new();
    case.generators.reserve(rows.n_rows());
    for row in rows.rows() {
        let r = RowReader {
            file,
            table: "gen",
            cols: &GEN_COLS,
            row,
        };
        let bus = lookup_bus(case, buses, &r, 0)?;
        let count = &mut per_bus[bus];
        *count += 1;
        // MBASE 0 is MATPOWER's "use baseMVA"; a negative machine base is an error.
        let mbase = r.fin(6)?;
        if mbase < 0.0 {
            return Err(err(
                file,
                r.row.cell(6).line,
                "gen.MBASE",
                format!("expected a positive machine base in MVA (0 = baseMVA), found {mbase}"),
            ));
        }
        // A machine on an isolated (type 4) bus is out of service, as PSS/E treats it.
        let mut in_service = r.status(7)?;
        if in_service && case.buses[bus].kind == BusType::Isolated {
            in_service = false;
            dead.push(format!("{}/{count}", case.buses[bus].number));
        }
        case.generators.push(Generator {
            bus,
            id: small_id(*count),
            in_service,
            pg: r.fin(1)? / base,
            qg: r.fin(2)? / base,
            qmax: r.num(3)? / base,
            qmin: r.num(4)? / base,
            vs: r.fin(5)?,
            reg_bus: bus,
            mbase: if mbase > 0.0 { mbase } else { base },
            r_source: 0.0,
            x_source: 0.0,
            pmax: r.num(8)? / base,
            pmin: r.num(9)? / base,
        });
    }
    if !dead.is_empty() {
        case.warnings.push(format!(
            "{}: {} in-service generators on isolated (type 4) buses set out of service: {}",
            file.display(),
            dead.len(),
            dead.join(", ")
        ));
    }
    Ok(())
}

fn read_branches(
    case: &mut Case,
    buses: &BusLookup,
    fields: &Fields<'_>,
    file: &Path,
) -> Result<(), ParseError> {
    let rows = matrix(fields, "branch", &BRANCH_COLS, file)?;
    let mut seen: IntMap<(usize, usize), usize> = IntMap::default();
    seen.reserve(rows.n_rows());
    let mut zero_z = Vec::new();
    case.branches.reserve(rows.n_rows());
    for row in rows.rows() {
        let r = RowReader {
            file,
            table: "branch",
            cols: &BRANCH_COLS,
            row,
        };
        let from = lookup_bus(case, buses, &r, 0)?;
        let to = lookup_bus(case, buses, &r, 1)?;
        let ratio = r.fin(8)?;
        let shift_deg = r.fin(9)?;
        let (br_r, mut br_x) = (r.fin(2)?, r.fin(3)?);
        if br_r == 0.0 && br_x == 0.0 {
            // No impedance at all: MATPOWER's Ybus would divide by zero. Kept as a jumper
            // of X = THRSHZ. A nonzero |X| < THRSHZ stays as given, as in MATPOWER.
            zero_z.push(r.row.line);
            br_x = THRSHZ;
        }
        let kind = if ratio != 0.0 || shift_deg != 0.0 {
            BranchKind::Transformer
        } else {
            BranchKind::Line
        };
        // Parallel circuits between the same pair get "1", "2", … in file order.
        let key = (from.min(to), from.max(to));
        let n = seen.entry(key).or_insert(0);
        *n += 1;
        case.branches.push(Branch {
            from,
            to,
            ckt: small_id(*n),
            kind,
            in_service: r.status(10)?,
            r: br_r,
            x: br_x,
            b: r.fin(4)?,
            g_from: 0.0,
            b_from: 0.0,
            g_to: 0.0,
            b_to: 0.0,
            tap: if ratio == 0.0 { 1.0 } else { ratio },
            shift_deg,
            rate_a: r.num(5)?,
            rate_b: r.num(6)?,
            rate_c: r.num(7)?,
        });
    }
    zero_impedance_warning(case, file, &zero_z, "R = X = 0");
    Ok(())
}

/// `n.to_string()`, without the formatting machinery for the usual one-digit ids.
fn small_id(n: usize) -> String {
    match u8::try_from(n) {
        Ok(d @ 0..=9) => char::from(b'0' + d).to_string(),
        _ => n.to_string(),
    }
}

fn read_bus_names(case: &mut Case, fields: &Fields<'_>, file: &Path) {
    let Some(field) = fields.get("bus_name") else {
        return;
    };
    match &field.value {
        Value::Cells(names) if names.len() == case.buses.len() => {
            for (bus, name) in case.buses.iter_mut().zip(names) {
                bus.name = name.trim().to_string();
            }
        }
        _ => case.warnings.push(format!(
            "{}:{}: mpc.bus_name skipped (not a cell array with one name per bus)",
            file.display(),
            field.line
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = "function mpc = mini
mpc.version = '2';
mpc.baseMVA = 100;
%% bus data
mpc.bus = [
\t1\t3\t0\t0\t0\t0\t1\t1.0\t0\t345\t1\t1.1\t0.9;
\t2\t1\t50 ...
   10\t0\t5\t2\t1\t0\t345\t1\t1.1\t0.9
\t3\t2\t1e1\t0\t0\t0\t2\t1\t0\t345\t1\t1.1\t0.9;];
mpc.gen = [1 0 0 Inf -Inf 1.02 100 1 250 0; 3 20 0 10 -10 1.01 0 1 50 0
 3 10 0 10 -10 1.01 0 0 50 0];
mpc.branch = [
1 2 0.01 0.1 0.02 0 0 0 0 0 1;
2 3 0.01 0.1 0.02 0 0 0 0.98 5 0;
];
mpc.gencost = [2 0 0 3 0 1 0];
mpc.areas = [1 1];
";

    #[test]
    fn mini_case_conventions() {
        let case = parse_matpower(MINI, Path::new("mini.m")).unwrap();
        assert_eq!(case.name, "mini");
        assert_eq!(case.buses.len(), 3);
        assert_eq!(case.buses[0].kind, BusType::Slack);
        assert_eq!(case.buses[1].area, 2);
        assert_eq!(case.areas.len(), 2);
        assert_eq!(case.loads.len(), 2);
        assert!((case.loads[0].p - 0.5).abs() < 1e-15);
        assert!((case.loads[1].p - 0.1).abs() < 1e-15);
        assert_eq!(case.shunts.len(), 1);
        assert!((case.shunts[0].b - 0.05).abs() < 1e-15);
        assert_eq!(case.generators.len(), 3);
        assert_eq!(case.generators[0].qmax, f64::INFINITY);
        assert_eq!(case.generators[2].id, "2");
        assert!(!case.generators[2].in_service);
        assert_eq!(case.generators[1].mbase, 100.0);
        assert_eq!(case.branches[0].kind, BranchKind::Line);
        assert_eq!(case.branches[0].tap, 1.0);
        assert_eq!(case.branches[1].kind, BranchKind::Transformer);
        assert_eq!(case.branches[1].tap, 0.98);
        assert!(!case.branches[1].in_service);
        assert_eq!(case.warnings.len(), 1, "{:?}", case.warnings);
        assert!(case.warnings[0].contains("mpc.areas"));
    }

    #[test]
    fn small_ids_are_decimal() {
        for n in [0, 1, 9, 10, 11, 99, 255, 256, 1000] {
            assert_eq!(small_id(n), n.to_string());
        }
    }

    #[test]
    fn errors_name_line_and_field() {
        let bad = MINI.replace("1\t1.0\t0\t345", "1\tabc\t0\t345");
        let e = parse_matpower(&bad, Path::new("m.m")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (6, "bus.VM"), "{e}");
        assert!(e
            .to_string()
            .starts_with("m.m:6: bus.VM: expected a number"));

        let short = MINI.replace("1 2 0.01 0.1 0.02 0 0 0 0 0 1;", "1 2 0.01 0.1;");
        let e = parse_matpower(&short, Path::new("m.m")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (13, "branch.BR_B"), "{e}");

        let unknown = MINI.replace("2 3 0.01", "2 7 0.01");
        let e = parse_matpower(&unknown, Path::new("m.m")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (14, "branch.T_BUS"), "{e}");
        assert!(e.message.contains("unknown bus 7"));
    }
}
