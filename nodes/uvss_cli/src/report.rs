//! `uvss bag report`: one self-contained HTML page of a bag (its info, the step table and the
//! figures as inline SVG), readable offline in any browser: no script, no external file.

use uvss_bag::analyze::{table_row, StepReport, TABLE_HEADER};

/// Text as HTML character data.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An SVG document as an element to inline: without the XML declaration, if any.
fn inline_svg(svg: &str) -> &str {
    match (svg.find("<?xml"), svg.find("<svg")) {
        (Some(_), Some(i)) => &svg[i..],
        _ => svg,
    }
}

fn step_table(reports: &[StepReport]) -> String {
    if reports.is_empty() {
        return "<p>No velocity step in this bag.</p>\n".into();
    }
    let cells = |tag: &str, row: &[String]| {
        row.iter()
            .map(|c| format!("<{tag}>{}</{tag}>", escape(c)))
            .collect::<String>()
    };
    let mut html = String::from("<table>\n<thead><tr>");
    html += &cells("th", &TABLE_HEADER.map(String::from));
    html += "</tr></thead>\n<tbody>\n";
    for r in reports {
        html += &format!("<tr>{}</tr>\n", cells("td", &table_row(r)));
    }
    html + "</tbody>\n</table>\n"
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em;color:#222}\
pre{background:#f6f6f6;padding:1em;overflow-x:auto}\
table{border-collapse:collapse;margin:1em 0}\
th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
th{background:#eee}figure{margin:1.5em 0}svg{max-width:100%;height:auto}";

/// The page: `title`, the bag's `info` text, its step `reports`, and the figures (SVG
/// documents, each titled inside).
pub fn html(title: &str, info: &str, reports: &[StepReport], figures: &[String]) -> String {
    let mut page = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n\
         <h2>Bag</h2>\n<pre>{}</pre>\n<h2>Velocity steps</h2>\n{}",
        escape(info),
        step_table(reports),
        t = escape(title),
    );
    page += "<h2>Figures</h2>\n";
    for svg in figures {
        page += &format!("<figure>\n{}\n</figure>\n", inline_svg(svg));
    }
    page + "</body>\n</html>\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_svg_inlined() {
        let page = html(
            "a <b> & c",
            "Topic: /x | Type: <t>",
            &[],
            &["<?xml version=\"1.0\"?>\n<svg></svg>".into()],
        );
        assert!(page.contains("<h1>a &lt;b&gt; &amp; c</h1>"));
        assert!(page.contains("Type: &lt;t&gt;"));
        assert!(page.contains("<figure>\n<svg></svg>"));
        assert!(!page.contains("<?xml"));
        assert!(page.contains("No velocity step"));
    }
}
