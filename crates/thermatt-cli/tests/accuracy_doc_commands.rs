//! Every command listed in docs/ACCURACY.md still runs, on a small configuration, and together they regenerate
//! every figure the report embeds.
//!
//! The test reads the `cargo run --release -p thermatt-cli -- …` lines of the report's `sh` blocks, drops any
//! `--out DIR`, appends `--small --out TMP`, and runs the `thermatt` binary from the workspace root. It then checks
//! that each image the report embeds (`![…](figures/accuracy/NAME.png)`) was written to TMP.

use std::path::{Path, PathBuf};
use std::process::Command;

const PREFIX: &str = "cargo run --release -p thermatt-cli -- ";

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn report() -> String {
    let path = workspace().join("docs/ACCURACY.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The argument lists of the report's commands.
fn commands(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut in_sh = false;
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_sh = t == "```sh";
            continue;
        }
        if let (true, Some(rest)) = (in_sh, t.strip_prefix(PREFIX)) {
            let mut args: Vec<String> = Vec::new();
            let mut words = rest.split_whitespace();
            while let Some(w) = words.next() {
                if w == "--out" {
                    words.next();
                } else if w != "--small" {
                    args.push(w.to_string());
                }
            }
            out.push(args);
        }
    }
    out
}

/// The figure files the report embeds.
fn figures(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in text.split("](figures/accuracy/").skip(1) {
        if let Some(name) = part.split(')').next() {
            out.push(name.to_string());
        }
    }
    out
}

#[test]
fn report_commands_run_small_and_make_every_figure() {
    let text = report();
    let cmds = commands(&text);
    assert!(
        cmds.len() >= 10,
        "expected the report to list its commands, found {}",
        cmds.len()
    );
    let tmp = std::env::temp_dir().join(format!("thermatt-accuracy-doc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for args in &cmds {
        let out = Command::new(env!("CARGO_BIN_EXE_thermatt"))
            .current_dir(workspace())
            .args(args)
            .arg("--small")
            .arg("--out")
            .arg(&tmp)
            .output()
            .unwrap_or_else(|e| panic!("cannot run thermatt {args:?}: {e}"));
        assert!(
            out.status.success(),
            "thermatt {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let figs = figures(&text);
    assert!(!figs.is_empty(), "the report embeds figures");
    for f in &figs {
        assert!(
            Path::new(&tmp).join(f).is_file(),
            "figure {f} is embedded in ACCURACY.md but no listed command writes it"
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_thermatt"))
            .current_dir(workspace())
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("cannot run thermatt: {e}"))
    };
    for args in [
        &["study", "flux-noise", "no/such/file.toml"][..],
        &["study", "orbit", "fixtures/dissertation/fluxes.toml"][..],
        &[
            "montecarlo",
            "--noise=-0.5",
            "--geometries",
            "1",
            "--no-plot",
            "--out",
            "/tmp/thermatt-bad",
        ][..],
        &[
            "plot-convergence",
            "fixtures/dissertation/case-1-1.toml",
            "--noise-rel",
            "nan",
            "--out",
            "/tmp/thermatt-bad",
        ][..],
        &["plot-cost", "no/such/file.toml"][..],
        &[
            "window-study",
            "--small",
            "--no-progress",
            "--min-lr",
            "1.5",
            "--out",
            "/tmp/thermatt-bad",
        ][..],
    ] {
        let out = run(args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.starts_with("thermatt: error:"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
