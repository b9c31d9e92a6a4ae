//! Self-contained HTML pages: relative links to the PNGs beside them, no script, no network.

use crate::table::Table;
use crate::verdict::Verdict;
use std::fmt::Write as _;

/// Escape text for HTML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// The bundled font, for a page that has it beside it.
const FONT_FACE: &str = "@font-face{font-family:'DejaVu Sans';src:url('DejaVuSans.ttf') format('truetype')}";

/// The narrowest a figure is shown [px]: on a narrower screen it scrolls in its box. At this
/// width the figures' smallest text (`style::MIN_FONT_SIZE_PX` of 1600 px) is 11 px.
pub const FIGURE_MIN_WIDTH_PX: u32 = 680;

const STYLE: &str = "body{font-family:'DejaVu Sans',sans-serif;margin:2em auto;max-width:1700px;color:#222;padding:0 1em;line-height:1.4}\
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ccc}\
.scroll{overflow-x:auto;max-width:100%}\
table{border-collapse:collapse;margin:.6em 0 1.2em}caption{text-align:left;font-weight:bold;padding:.3em 0}\
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}td.n{text-align:right;white-space:nowrap}td.w{overflow-wrap:anywhere}\
th{background:#f2f2f2}figure{margin:1.2em 0}img{max-width:100%;height:auto;border:1px solid #ddd}\
figure.table{margin:.6em 0 1.2em}figure.table figcaption{font-weight:bold;color:#222;margin:0 0 .3em}figure.table table{margin:0}\
.figbox{overflow-x:auto;max-width:100%}.figbox img{min-width:680px}\
figcaption{color:#555;margin-top:.3em}.warn{color:#8a4b00}\
.verdict{border:2px solid #0072b2;background:#f5f9fc;padding:.2em 1.2em .8em;margin:1em 0 1.6em}\
.verdict h2{border:none;margin-top:.4em}.verdict h3{font-size:1.05em;margin:.8em 0 .2em}\
.verdict .headline{font-size:1.15em;font-weight:bold;overflow-wrap:anywhere}.verdict table{background:#fff}\
.verdict th[scope=row]{font-weight:normal;text-align:left}\
ul.caveats{padding-left:1.2em;margin:.2em 0;overflow-wrap:anywhere}ul.caveats li{margin:.45em 0}ul.caveats .action{color:#333}\
.ok{color:#1b6e3a}p,h1,h2,figcaption,dd{overflow-wrap:break-word}dt{font-weight:bold;float:left;clear:left;width:9em}dd{margin-left:10em}\
@media print{@page{size:auto;margin:15mm}body{max-width:none;margin:0;padding:0}\
figure,table,.scroll,dl{break-inside:avoid;page-break-inside:avoid}h2{break-after:avoid;page-break-after:avoid}\
figure:not(.table) figcaption{break-before:avoid}.scroll,.figbox{overflow:visible}.figbox img{min-width:0}a[href$='.svg']{display:none}}";

/// A cell that reads as a number (digits, signs, exponent, %, ±, /): it must not wrap.
fn is_number_like(cell: &str) -> bool {
    let c = cell.trim();
    c.chars().any(|ch| ch.is_ascii_digit()) && c.chars().all(|ch| "0123456789.+-−eE% ±/(),".contains(ch))
}

/// A page under construction.
pub struct Page {
    body: String,
    title: String,
}

impl Page {
    /// A page with a title.
    pub fn new(title: &str) -> Self {
        Self { body: String::new(), title: title.to_owned() }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str) {
        let _ = writeln!(self.body, "<h2>{}</h2>", escape(text));
    }

    /// The verdict, as the page's first section (`<section class="verdict">`).
    pub fn verdict(&mut self, v: &Verdict) {
        self.body.push_str("<section class=\"verdict\">\n<h2>Verdict</h2>\n");
        let _ = writeln!(self.body, "<p class=\"headline\">{}</p>", escape(&v.headline));
        if !v.facts.is_empty() {
            self.body.push_str("<div class=\"scroll\"><table class=\"facts\">\n");
            for (quantity, value) in &v.facts {
                let class = if is_number_like(value) { " class=\"n\"" } else { "" };
                let _ = writeln!(
                    self.body,
                    "<tr><th scope=\"row\">{}</th><td{class}>{}</td></tr>",
                    escape(quantity),
                    escape(value)
                );
            }
            self.body.push_str("</table></div>\n");
        }
        if let Some(t) = &v.table {
            self.table(t);
        }
        if v.caveats.is_empty() {
            self.body.push_str("<p class=\"ok\">No caveats: nothing found that limits this answer.</p>\n");
        } else {
            let _ = writeln!(self.body, "<h3>Caveats ({})</h3>\n<ul class=\"caveats\">", v.caveats.len());
            for c in &v.caveats {
                let _ =
                    write!(self.body, "<li class=\"warn\"><span class=\"warn\">{}</span>", escape(&c.text));
                if !c.action.is_empty() {
                    let _ = write!(
                        self.body,
                        "<br><span class=\"action\">What to do: {}</span>",
                        escape(&c.action)
                    );
                }
                self.body.push_str("</li>\n");
            }
            self.body.push_str("</ul>\n");
        }
        self.body.push_str("</section>\n");
    }

    /// A table.
    pub fn table(&mut self, t: &Table) {
        // A wide table scrolls inside its box on a narrow screen; its caption stays outside
        // that box, so that it wraps to the page's width instead of being cut.
        self.body.push_str("<figure class=\"table\">");
        if !t.caption.is_empty() {
            let _ = write!(self.body, "<figcaption>{}</figcaption>", escape(&t.caption));
        }
        let _ = writeln!(self.body, "<div class=\"scroll\"><table>");
        if !t.header.is_empty() {
            self.body.push_str("<tr>");
            for h in &t.header {
                let _ = write!(self.body, "<th>{}</th>", escape(h));
            }
            self.body.push_str("</tr>\n");
        }
        for row in &t.rows {
            self.body.push_str("<tr>");
            for c in row {
                // Numbers align right and never wrap ("4.8190e-5" stays whole); text wraps.
                // A long unbroken token (a SHA-256, a path) may break anywhere, so that the
                // table fits a phone; other text wraps at spaces.
                let class = if is_number_like(c) {
                    " class=\"n\""
                } else if c.split_whitespace().any(|w| w.chars().count() > 24) {
                    " class=\"w\""
                } else {
                    ""
                };
                let _ = write!(self.body, "<td{class}>{}</td>", escape(c));
            }
            self.body.push_str("</tr>\n");
        }
        let _ = writeln!(self.body, "</table></div></figure>");
    }

    /// The abbreviations used on the page, each defined once.
    pub fn glossary(&mut self, terms: &[(&str, &str)]) {
        self.heading("Abbreviations");
        self.body.push_str("<dl>\n");
        for (term, meaning) in terms {
            let _ = writeln!(self.body, "<dt>{}</dt><dd>{}</dd>", escape(term), escape(meaning));
        }
        self.body.push_str("</dl>\n");
    }

    /// A figure showing `file` beside the page, linking its vector copy `svg`.
    pub fn figure(&mut self, file: &str, svg: &str, caption: &str) {
        let _ = writeln!(
            self.body,
            "<figure><div class=\"figbox\"><img src=\"{f}\" alt=\"{c}\" width=\"1600\" height=\"1000\"></div><figcaption>{c} <a href=\"{s}\">(SVG)</a></figcaption></figure>",
            f = escape(file),
            s = escape(svg),
            c = escape(caption)
        );
    }

    /// The finished document.
    pub fn finish(self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{t}</title>\n<style>{f}{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n{b}<p style=\"color:#777\">Generated by evld {v}.</p>\n</body>\n</html>\n",
            t = escape(&self.title),
            f = FONT_FACE,
            b = self.body,
            v = env!("CARGO_PKG_VERSION")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_style_holds_figures_to_their_minimum_width() {
        assert!(STYLE.contains(&format!(".figbox img{{min-width:{FIGURE_MIN_WIDTH_PX}px}}")));
        let smallest = crate::style::MIN_FONT_SIZE_PX * f64::from(FIGURE_MIN_WIDTH_PX) / 1600.0;
        assert!(smallest >= 11.0, "{smallest} px");
    }
}
