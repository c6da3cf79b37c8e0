//! `uvss bag export`: one topic as a flat CSV, a column per leaf field (`header.stamp.sec`,
//! `pose.covariance.3`), preceded by the log time.

use std::io::Write;

use crate::read::Bag;
use crate::BagError;

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Write `topic` of `bag` as CSV to `out`; returns the number of rows.
pub fn export_csv(bag: &Bag, topic: &str, out: &mut impl Write) -> Result<usize, BagError> {
    let rows: Vec<(u64, Vec<(String, String)>)> = bag
        .decoded(topic)?
        .into_iter()
        .map(|(t, v)| (t, v.flatten()))
        .collect();
    // Columns in order of first appearance: variable-length fields widen the table.
    let mut columns: Vec<String> = Vec::new();
    for (_, fields) in &rows {
        for (k, _) in fields {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    let io = |e: std::io::Error| BagError::io(&bag.file, e);
    let header: Vec<String> = std::iter::once("log_time_ns".to_string())
        .chain(columns.iter().map(|c| csv_field(c)))
        .collect();
    writeln!(out, "{}", header.join(",")).map_err(io)?;
    for (t, fields) in &rows {
        let mut line = vec![t.to_string()];
        for c in &columns {
            line.push(
                fields
                    .iter()
                    .find(|(k, _)| k == c)
                    .map(|(_, v)| csv_field(v))
                    .unwrap_or_default(),
            );
        }
        writeln!(out, "{}", line.join(",")).map_err(io)?;
    }
    Ok(rows.len())
}
