//! `cellarray-fuzz [ITERATIONS] [SEED]`: a long fuzzing campaign (see the library's docs).
//! Findings are written to `target/fuzz-findings/` (one file each) and the exit code is 1
//! when there are any. Progress goes to stderr every 1,000 inputs.
#![allow(clippy::disallowed_methods)] // the fuzzer writes its own findings

use std::path::PathBuf;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let iterations = args.first().and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let seed = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let cfg = cellarray_fuzz::Config {
        seed,
        iterations,
        compile_c: 40,
        compile_rust: 10,
        work: root.join("target/fuzz-work"),
        root: root.clone(),
        progress: Some(Box::new(|i| {
            if i % 1000 == 0 {
                eprintln!("{i} inputs");
            }
        })),
    };
    let r = cellarray_fuzz::campaign(cfg);
    println!(
        "{} inputs: {} compiled, {} models stamped and simulated; emitted C compiled: {}, emitted Rust checked: {}; {} finding(s)",
        r.inputs, r.compiled, r.stamped, r.c_compiled, r.rust_checked, r.findings.len()
    );
    let mut findings = r.findings;
    if let Some(include) = fmi2_headers() {
        match cellarray_fuzz::fmi::sequences(
            &include,
            &root.join("target/fuzz-work/fmi"),
            seed,
            40,
            1000,
        ) {
            Ok(run) => println!(
                "FMI call sequences: {} FMUs × 1000, none broke the standard's tables",
                run.models
            ),
            Err(f) => findings.push(f),
        }
    }
    let dir = root.join("target/fuzz-findings");
    let _ = std::fs::create_dir_all(&dir);
    for (k, f) in findings.iter().enumerate() {
        println!("finding {k}: {}", f.what);
        let _ = std::fs::write(dir.join(format!("finding-{seed}-{k}.cell")), &f.input);
    }
    if findings.is_empty() {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::from(1)
    }
}

/// fmpy's FMI 2.0 headers, when `CELLARRAY_PYTHON` names a Python with fmpy.
fn fmi2_headers() -> Option<PathBuf> {
    let python = std::env::var("CELLARRAY_PYTHON").ok()?;
    let out = std::process::Command::new(python)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}
