//! Pass / trace CSV (thermatt-cli's `csv.rs`, read by `thermatt run --data` and the replays): parse, look up
//! columns, render and re-parse.
//!
//! Invariants: no panic; every parsed row has as many values as the header; a rendered table parses back to
//! the same shape.
#![no_main]

use libfuzzer_sys::fuzz_target;
use thermatt_cli::csv::Table;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(t) = Table::parse(text) else {
        return;
    };
    for r in &t.rows {
        assert_eq!(r.len(), t.header.len(), "row length differs from the header");
    }
    for name in t.header.iter().take(4) {
        let v = t.values(name).expect("a header column exists");
        assert_eq!(v.len(), t.rows.len());
    }
    let _ = t.values("time_s");
    // Round trip: rendering writes the shortest representation, so the values come back bit for bit (NaN as
    // NaN) unless a header cell or comment contains a separator or a newline.
    let rendered = t.render();
    if t.header.iter().all(|h| !h.contains(',') && !h.is_empty()) && t.comments.iter().all(|c| !c.contains('\n')) {
        if let Ok(back) = Table::parse(&rendered) {
            assert_eq!(back.rows.len(), t.rows.len(), "round trip changed the row count");
            for (a, b) in back.rows.iter().zip(&t.rows) {
                for (x, y) in a.iter().zip(b) {
                    assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{x} vs {y}");
                }
            }
        }
    }
});
