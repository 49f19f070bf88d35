//! `report.html`: one self-contained page made from a report's Markdown — headings,
//! paragraphs, lists, tables — with every image inlined (SVG as markup, PNG as a `data:`
//! URI), so it opens anywhere with no network and no other file.

use std::path::Path;

use anyhow::Context;

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;max-width:1280px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:1em 0;font-size:0.88em}th,td{border:1px solid #ccc;padding:3px 7px;text-align:left;vertical-align:top}\
th{background:#f0f0f0}tr:nth-child(even) td{background:#fafafa}code{background:#f4f4f4;padding:0 3px}\
figure{margin:1.2em 0}figcaption{font-size:0.85em;color:#555}img,svg{max-width:100%;height:auto}\
h1,h2,h3{border-bottom:1px solid #eee;padding-bottom:0.2em}.gallery{display:flex;flex-wrap:wrap;gap:1em}\
.gallery figure{flex:1 1 560px;margin:0}";

/// Checks every image once the page has loaded and reports a broken one on the console
/// and in `data-images` of the body (what `cargo xtask report-check` reads).
const CHECK: &str = "window.addEventListener('load',function(){var bad=[];\
document.querySelectorAll('img').forEach(function(i){if(!i.complete||i.naturalWidth===0){bad.push(i.alt||i.src.slice(0,40));}});\
document.body.setAttribute('data-images',bad.length?'broken':'ok');\
document.body.setAttribute('data-image-count',String(document.images.length+document.querySelectorAll('svg').length));\
bad.forEach(function(b){console.error('image did not load: '+b);});});";

/// Converts `md` to a self-contained page; images are read from `dir`.
pub fn from_markdown(title: &str, md: &str, dir: &Path) -> anyhow::Result<String> {
    let mut body = String::new();
    let lines: Vec<&str> = md.lines().collect();
    let mut para: Vec<&str> = Vec::new();
    let mut i = 0;
    let flush = |para: &mut Vec<&str>, body: &mut String| {
        if !para.is_empty() {
            body.push_str(&format!("<p>{}</p>\n", inline(&para.join(" "))));
            para.clear();
        }
    };
    while i < lines.len() {
        let line = lines[i].trim_end();
        let t = line.trim_start();
        if t.is_empty() {
            flush(&mut para, &mut body);
            i += 1;
        } else if let Some((level, text)) = heading(t) {
            flush(&mut para, &mut body);
            body.push_str(&format!("<h{level}>{}</h{level}>\n", inline(text)));
            i += 1;
        } else if t.starts_with('|') {
            flush(&mut para, &mut body);
            let start = i;
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                i += 1;
            }
            body.push_str(&table(&lines[start..i]));
        } else if t.starts_with("- ") || t.starts_with("* ") {
            flush(&mut para, &mut body);
            body.push_str("<ul>\n");
            while i < lines.len() {
                let l = lines[i].trim_start();
                if let Some(item) = l.strip_prefix("- ").or_else(|| l.strip_prefix("* ")) {
                    body.push_str(&format!("<li>{}</li>\n", inline(item)));
                    i += 1;
                } else {
                    break;
                }
            }
            body.push_str("</ul>\n");
        } else if image(t).is_some() {
            flush(&mut para, &mut body);
            let mut figures = Vec::new();
            while i < lines.len() {
                let l = lines[i].trim();
                if let Some((alt, file)) = image(l) {
                    figures.push(figure(alt, file, dir)?);
                    i += 1;
                } else if l.is_empty()
                    && lines.get(i + 1).is_some_and(|n| image(n.trim()).is_some())
                {
                    i += 1;
                } else {
                    break;
                }
            }
            if figures.len() > 1 {
                body.push_str(&format!(
                    "<div class=\"gallery\">\n{}</div>\n",
                    figures.concat()
                ));
            } else {
                body.push_str(&figures.concat());
            }
        } else {
            para.push(t);
            i += 1;
        }
    }
    flush(&mut para, &mut body);
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n<script>{CHECK}</script>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    ))
}

fn heading(t: &str) -> Option<(usize, &str)> {
    let level = t.chars().take_while(|c| *c == '#').count();
    (1..=6)
        .contains(&level)
        .then(|| t[level..].strip_prefix(' '))
        .flatten()
        .map(|text| (level, text))
}

/// `![alt](file)` alone on a line.
fn image(t: &str) -> Option<(&str, &str)> {
    let rest = t.strip_prefix("![")?;
    let (alt, rest) = rest.split_once("](")?;
    let file = rest.strip_suffix(')')?;
    (!file.contains(' ')).then_some((alt, file))
}

fn figure(alt: &str, file: &str, dir: &Path) -> anyhow::Result<String> {
    let path = dir.join(file);
    let lower = file.to_ascii_lowercase();
    let content = if lower.ends_with(".svg") {
        let svg = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let start = svg.find("<svg").unwrap_or(0);
        format!(
            "<div role=\"img\" aria-label=\"{}\">{}</div>",
            escape(alt),
            &svg[start..]
        )
    } else {
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let mime = if lower.ends_with(".png") {
            "image/png"
        } else {
            "application/octet-stream"
        };
        format!(
            "<img alt=\"{}\" src=\"data:{mime};base64,{}\">",
            escape(alt),
            base64(&bytes)
        )
    };
    Ok(format!(
        "<figure>{content}<figcaption>{}</figcaption></figure>\n",
        inline(alt)
    ))
}

fn table(rows: &[&str]) -> String {
    let cells = |r: &str| -> Vec<String> {
        let r = r.trim();
        let r = r.strip_prefix('|').unwrap_or(r);
        let r = r.strip_suffix('|').unwrap_or(r);
        r.split('|').map(|c| c.trim().to_string()).collect()
    };
    let is_rule = |r: &str| {
        cells(r)
            .iter()
            .all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':' | ' ')))
    };
    let mut out = String::from("<table>\n");
    let (head, body) = match rows {
        [h, rule, rest @ ..] if is_rule(rule) => (Some(*h), rest),
        _ => (None, rows),
    };
    if let Some(h) = head {
        out.push_str("<thead><tr>");
        for c in cells(h) {
            out.push_str(&format!("<th>{}</th>", inline(&c)));
        }
        out.push_str("</tr></thead>\n");
    }
    out.push_str("<tbody>\n");
    for r in body {
        out.push_str("<tr>");
        for c in cells(r) {
            out.push_str(&format!("<td>{}</td>", inline(&c)));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody></table>\n");
    out
}

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    crate::svg::escape(s)
}

/// `**bold**`, `` `code` `` and `[text](url)` (links to files beside the report); the rest
/// is escaped.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(k) = rest.find(['`', '*', '[']) {
        out.push_str(&escape(&rest[..k]));
        let tail = &rest[k..];
        let done = if let Some(t) = tail.strip_prefix('`') {
            t.find('`').map(|e| {
                out.push_str(&format!("<code>{}</code>", escape(&t[..e])));
                &t[e + 1..]
            })
        } else if let Some(t) = tail.strip_prefix("**") {
            t.find("**").map(|e| {
                out.push_str(&format!("<strong>{}</strong>", inline(&t[..e])));
                &t[e + 2..]
            })
        } else if let Some(t) = tail.strip_prefix('[') {
            t.split_once("](").and_then(|(text, r)| {
                r.find(')').map(|e| {
                    out.push_str(&format!(
                        "<a href=\"{}\">{}</a>",
                        escape(&r[..e]),
                        inline(text)
                    ));
                    &r[e + 1..]
                })
            })
        } else {
            None
        };
        match done {
            Some(r) => rest = r,
            None => {
                out.push_str(&escape(&tail[..1]));
                rest = &tail[1..];
            }
        }
    }
    out.push_str(&escape(rest));
    out
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn markdown_becomes_a_page_with_tables_and_inlined_images() {
        let dir = std::env::temp_dir().join(format!("gridswitch-html-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.svg"), "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><circle r=\"1\"/></svg>").unwrap();
        std::fs::write(dir.join("b.png"), [137u8, 80, 78, 71]).unwrap();
        let md = "# Title\n\nSome **bold** and `code` <x>.\n\n| A | B |\n|---|---|\n| 1 | 2 |\n\n- one\n- two\n\n![net](a.svg)\n\n![plot](b.png)\n";
        let html = from_markdown("t", md, &dir).unwrap();
        assert!(html.contains("<h1>Title</h1>"));
        assert!(html.contains("<strong>bold</strong> and <code>code</code> &lt;x&gt;."));
        assert!(html.contains("<th>A</th><th>B</th>") && html.contains("<td>1</td><td>2</td>"));
        assert!(html.contains("<li>two</li>"));
        assert!(html.contains("<svg xmlns") && !html.contains("<?xml"));
        assert!(html.contains("src=\"data:image/png;base64,iVBORw==\""));
        assert!(html.contains("class=\"gallery\""));
        assert!(from_markdown("t", "![missing](nope.png)\n", &dir).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
