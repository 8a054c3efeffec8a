//! Every model of every example file, emitted as C and as an FMU, compiles under the
//! README's flags (`gcc -std=c99 -O2 -Wall -Wextra -Wpedantic -Werror`; the FMU against
//! fmpy's FMI headers, as `fmpy compile --warning-as-error` builds it), and so do degenerate
//! mechanisms: one without elements along a path (`examples/arm26.cell`'s `ArmMechanics`
//! has none), a path through one point twice, a link of zero length. Those zero-length paths
//! are warned about (W0203).
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

mod codegen_support;

use std::path::Path;
use std::process::Command;

use cellc::codegen::{self, Options};
use cellc::driver::{Generated, Target};
use cellc::stamp::StateSpace;
use codegen_support as sup;

const DEGENERATE: &str = "
system Twice {
    coord phi = 0.5;
    link arm revolute phi { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }
    point a on ground at (0.1, 0);
    point b on arm at (0, -0.2);
    path p = a, b, b;
    element s = Spring(k = 10) along p ref 0.1;
    output l = length(p);
}
system ZeroLink {
    coord phi = 0.5;
    link arm revolute phi { length = 0; com = 0; mass = 1; inertia = 0.01; }
    point a on ground at (0, 0);
    point b on arm at (0, 0);
    path p = a, b;
    element s = Spring(k = 10) along p ref 0.1;
    output l = length(p);
}
system NoPath {
    coord phi = 0.5;
    link arm revolute phi { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }
    element m = Torque along phi;
    output q = phi;
}
";

const FLAGS: [&str; 6] = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
];

/// gcc with the README's flags on `files` (written to `dir`); the messages when it fails.
fn gcc(dir: &Path, files: &[(String, String)], include: Option<&Path>) -> Result<(), String> {
    std::fs::create_dir_all(dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    for (name, _) in files.iter().filter(|f| f.0.ends_with(".c")) {
        let mut cmd = Command::new("gcc");
        cmd.args(FLAGS);
        if let Some(i) = include {
            cmd.arg("-I").arg(i);
        }
        let out = cmd
            .arg("-c")
            .arg(dir.join(name))
            .arg("-o")
            .arg(dir.join("o.o"))
            .output()
            .expect("run gcc");
        if !out.status.success() || !out.stderr.is_empty() {
            return Err(String::from_utf8_lossy(&out.stderr).into_owned());
        }
    }
    Ok(())
}

/// Every model of the source, stamped: `(name, state space)`.
fn models(c: &cellc::Compilation) -> Vec<(String, StateSpace)> {
    let m = c.module.as_ref().expect("compiles");
    m.arrays
        .iter()
        .map(|a| a.name.clone())
        .chain(m.systems.iter().map(|s| s.name.clone()))
        .filter_map(|n| cellc::stamp::stamp(m, &n).ok().map(|ss| (n, ss)))
        .collect()
}

/// The C and the FMU source of every model of `c` compile; the failures, one per line.
fn compile_all(tag: &str, c: &cellc::Compilation, include: Option<&Path>) -> Vec<String> {
    let mut failed = Vec::new();
    for (name, ss) in models(c) {
        let o = Options {
            source: format!("{tag}.cell"),
            strategy: None,
            cs_step: 1e-4,
        };
        let Generated::C(files) = cellc::driver::generate(&ss, Target::C, &o) else {
            unreachable!("asked for C")
        };
        let dir = sup::scratch(&format!("examples_compile/{tag}/{name}"));
        if let Err(e) = gcc(&dir.join("c"), &files, None) {
            failed.push(format!("{tag} {name} (C): {e}"));
        }
        if let Some(include) = include {
            let p = codegen::c::prefix(&ss);
            let fmu = vec![(
                format!("{p}.c"),
                codegen::fmu::source(&ss, &o, o.strategy_for(&ss)),
            )];
            if let Err(e) = gcc(&dir.join("fmu"), &fmu, Some(include)) {
                failed.push(format!("{tag} {name} (FMU): {e}"));
            }
        }
    }
    failed
}

#[test]
fn every_example_model_compiles_as_c_and_fmu_under_the_readme_flags() {
    let include = sup::python("the FMU part of the example compile").map(|p| sup::fmi2_headers(&p));
    let mut failed = Vec::new();
    let mut files: Vec<_> = std::fs::read_dir(sup::root().join("examples"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "cell"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    for f in &files {
        let c = cellc::compile_file(f);
        assert!(!c.has_errors(), "{}", c.render(false));
        let tag = f.file_stem().unwrap().to_string_lossy().into_owned();
        failed.extend(compile_all(&tag, &c, include.as_deref()));
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn degenerate_mechanisms_compile_and_their_zero_length_paths_are_warned_about() {
    let include =
        sup::python("the FMU part of the degenerate compile").map(|p| sup::fmi2_headers(&p));
    let c = cellc::compile_str("degenerate.cell", DEGENERATE);
    assert!(!c.has_errors(), "{}", c.render(false));
    let warned: Vec<String> = c
        .diagnostics
        .iter()
        .map(|d| {
            format!(
                "{} {} @ {}",
                d.code,
                d.message,
                c.sources.location(d.primary_span().unwrap())
            )
        })
        .collect();
    assert_eq!(
        warned,
        [
            "W0203 a segment of path `p` has zero length at every posture: `b` and `b` are one place @ degenerate.cell:7:20",
            "W0203 path `p` has zero length at every posture: `a` and `b` are one place @ degenerate.cell:16:17",
        ],
        "{}",
        c.render(false)
    );
    let failed = compile_all("degenerate", &c, include.as_deref());
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}
