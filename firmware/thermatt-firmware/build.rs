//! With the `emulator` feature, compiles the IHCP fixture trace `fixtures/ihcp/drtp1_orbit.csv` into a table of
//! plate temperatures in 0.01 °C (the fixture's values are multiples of its 0.02 K quantum, so this is exact);
//! and the six-sensor case-2 window `firmware/data/case2_window.csv` (written by `firmware/gen-trace.py`).

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_EMULATOR").is_none() {
        return;
    }
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let csv = manifest.join("../../fixtures/ihcp/drtp1_orbit.csv");
    println!("cargo:rerun-if-changed={}", csv.display());
    let text = std::fs::read_to_string(&csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let (ti, yi) = (col("time_s"), col("temperature_c"));
    let mut times = Vec::new();
    let mut centi = Vec::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let t: f64 = f[ti].parse().expect("time_s");
        let y: f64 = f[yi].parse().expect("temperature_c");
        let c = (y * 100.0).round();
        assert!((c - y * 100.0).abs() < 1e-6, "{y} is not a multiple of 0.01 °C");
        times.push(t);
        centi.push(c as i16);
    }
    let dt = times[1] - times[0];
    for w in times.windows(2) {
        assert!((w[1] - w[0] - dt).abs() < 1e-9, "non-uniform time step");
    }
    let mut out = String::new();
    writeln!(out, "/// Sample interval of the trace (µs).").unwrap();
    writeln!(out, "pub const DRTP1_ORBIT_DT_US: u64 = {};", (dt * 1e6).round() as u64).unwrap();
    writeln!(
        out,
        "/// Plate temperatures (0.01 °C), `fixtures/ihcp/drtp1_orbit.csv`."
    )
    .unwrap();
    writeln!(
        out,
        "pub static DRTP1_ORBIT_CENTI_C: [i16; {}] = {:?};",
        centi.len(),
        centi
    )
    .unwrap();
    case2_window(&manifest, &mut out);
    let dest = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("trace.rs");
    std::fs::write(dest, out).expect("write trace.rs");
}

/// The six-sensor window of the case-2 pass: one 0.01 °C column per plate.
fn case2_window(manifest: &std::path::Path, out: &mut String) {
    let csv = manifest.join("../data/case2_window.csv");
    println!("cargo:rerun-if-changed={}", csv.display());
    let text = std::fs::read_to_string(&csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut rows = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = rows.next().expect("header").split(',').collect();
    assert_eq!(header.len(), 8, "time_s, six plates, in_shadow");
    let mut times = Vec::new();
    let mut cols: Vec<Vec<i16>> = vec![Vec::new(); 6];
    for l in rows {
        let f: Vec<i64> = l.split(',').map(|x| x.parse().expect("integer")).collect();
        times.push(f[0]);
        for (c, col) in cols.iter_mut().enumerate() {
            col.push(i16::try_from(f[c + 1]).expect("i16"));
        }
    }
    for w in times.windows(2) {
        assert_eq!(w[1] - w[0], 1, "1 s steps");
    }
    writeln!(out, "/// Pass time of the first sample of the case-2 window (s).").unwrap();
    writeln!(out, "pub const CASE2_WINDOW_START_S: u32 = {};", times[0]).unwrap();
    writeln!(out, "/// Sample interval of the case-2 window (µs).").unwrap();
    writeln!(out, "pub const CASE2_WINDOW_DT_US: u64 = 1_000_000;").unwrap();
    // Keyframe + delta encoding (lossless, half the flash of i16): every KEY_EVERY-th sample is stored whole, the
    // others as an i8 step from the previous sample.
    let key_every = 64usize;
    let mut keys: Vec<Vec<i16>> = Vec::new();
    let mut deltas: Vec<Vec<i8>> = Vec::new();
    for col in &cols {
        let mut k = Vec::new();
        let mut d = Vec::new();
        for (i, &c) in col.iter().enumerate() {
            if i % key_every == 0 {
                k.push(c);
                d.push(0i8);
            } else {
                let step = i32::from(c) - i32::from(col[i - 1]);
                d.push(i8::try_from(step).unwrap_or_else(|_| panic!("step {step} at {i} does not fit an i8")));
            }
        }
        keys.push(k);
        deltas.push(d);
    }
    writeln!(out, "/// Keyframe spacing of the case-2 window's encoding (samples).").unwrap();
    writeln!(out, "pub const CASE2_WINDOW_KEY_EVERY: usize = {key_every};").unwrap();
    writeln!(
        out,
        "/// Plate temperatures (0.01 °C) of the case-2 window at every keyframe, per plate (+X +Y +Z −X −Y −Z)."
    )
    .unwrap();
    writeln!(
        out,
        "pub static CASE2_WINDOW_KEYS: [[i16; {}]; 6] = {:?};",
        keys[0].len(),
        keys
    )
    .unwrap();
    writeln!(
        out,
        "/// Steps (0.01 °C) from the previous sample of the case-2 window (0 at keyframes), per plate."
    )
    .unwrap();
    writeln!(
        out,
        "pub static CASE2_WINDOW_DELTAS: [[i8; {}]; 6] = {:?};",
        times.len(),
        deltas
    )
    .unwrap();
}
