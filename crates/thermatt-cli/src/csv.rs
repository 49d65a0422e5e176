//! Minimal CSV for sensor traces: `#` comment lines (provenance), one header line, numeric rows.

use core::fmt::Write as _;

/// A parsed numeric table.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Comment lines without the leading `#`.
    pub comments: Vec<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of values, each as long as the header.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Parses text; errors name the line.
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut comments = Vec::new();
        let mut header: Option<Vec<String>> = None;
        let mut rows = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() {
                continue;
            }
            if let Some(c) = line.strip_prefix('#') {
                comments.push(c.trim().to_string());
                continue;
            }
            match &header {
                None => header = Some(line.split(',').map(|s| s.trim().to_string()).collect()),
                Some(h) => {
                    let vals: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
                    let vals = vals.map_err(|e| format!("line {}: {e}", i + 1))?;
                    if vals.len() != h.len() {
                        return Err(format!("line {}: {} fields, header has {}", i + 1, vals.len(), h.len()));
                    }
                    rows.push(vals);
                }
            }
        }
        let header = header.ok_or_else(|| "no header line".to_string())?;
        Ok(Table { comments, header, rows })
    }

    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The values of a named column.
    pub fn values(&self, name: &str) -> Result<Vec<f64>, String> {
        let i = self
            .column(name)
            .ok_or_else(|| format!("missing column `{name}` (have: {})", self.header.join(",")))?;
        Ok(self
            .rows
            .iter()
            .map(|r| r.get(i).copied().unwrap_or(f64::NAN))
            .collect())
    }

    /// Renders comments, header and rows (values with `{}` formatting, i.e. shortest round-trip).
    pub fn render(&self) -> String {
        let mut s = String::new();
        for c in &self.comments {
            let _ = writeln!(s, "# {c}");
        }
        let _ = writeln!(s, "{}", self.header.join(","));
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
            let _ = writeln!(s, "{}", line.join(","));
        }
        s
    }
}

/// Writes `text` to `path`, or to stdout when `path` is `None` or `-`.
pub fn write_out(path: Option<&std::path::Path>, text: &str) -> Result<(), String> {
    match path {
        Some(p) if p.as_os_str() != "-" => std::fs::write(p, text).map_err(|e| format!("{}: {e}", p.display())),
        _ => {
            use std::io::Write as _;
            std::io::stdout().write_all(text.as_bytes()).map_err(|e| e.to_string())
        }
    }
}
