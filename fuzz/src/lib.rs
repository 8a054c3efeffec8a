//! `cellarray-fuzz`: a fuzzer of the compiler on stable Rust. It owns the input generation
//! (mutations of seed models and models generated from the grammar), one run of an input
//! through every stage (parse → check → stamp → a few RK4 steps → emit Rust and C) with
//! panics caught, and compiling a sample of the emitted C (gcc) and Rust (`cargo check`
//! against the runtime).
//!
//! What counts as a finding: a panic in any stage, a non-finite value where the stages
//! promise a finite one (a stamped matrix entry), emitted C that gcc rejects, emitted Rust
//! that does not type-check. A user error (diagnostics, a stamping error, a divergence) is
//! the expected answer to bad input and is not a finding.
//!
//! Everything is deterministic for a seed: the generator is a splitmix64 stream.
//!
//! [`fmi`] runs random FMI 2.0 call sequences on the FMUs of generated models, checked
//! against the standard's state tables; [`nested`] generates macro-cells nested to random
//! widths and depths, which the expansion limit must refuse or let through.

#![allow(clippy::disallowed_methods)] // the fuzzer's own corpus and scratch crates

pub mod fmi;
pub mod nested;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use cellarray::integrate::Rk4;
use cellarray::{Model, SparseModel};
use cellc::codegen::Options;
use cellc::driver::{Generated, Target};

/// A deterministic random stream (splitmix64).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    pub fn chance(&mut self, percent: u64) -> bool {
        self.next_u64() % 100 < percent
    }
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// The seed models: every `.cell` file under `examples/` and the compiler's test models,
/// as (path relative to the repository, text), sorted by path.
pub fn seeds(root: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for dir in [
        "examples",
        "compiler/tests/models",
        "compiler/tests/diagnostics",
    ] {
        collect(&root.join(dir), root, &mut out);
    }
    out.sort();
    out
}

fn collect(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, root, out);
        } else if p.extension().is_some_and(|x| x == "cell") {
            if let Ok(text) = std::fs::read_to_string(&p) {
                let rel = p.strip_prefix(root).unwrap_or(&p).display().to_string();
                out.push((rel, text));
            }
        }
    }
}

/// Tokens the mutator inserts: the language's punctuation and keywords, extreme numbers,
/// reserved names, and pieces of fingerprints.
const TOKENS: &[&str] = &[
    ";",
    "{",
    "}",
    "(",
    ")",
    "[",
    "]",
    "|",
    ",",
    "=",
    "#",
    "&",
    "+",
    "-",
    "*",
    "/",
    "^",
    "<",
    "==",
    "cell",
    "array",
    "system",
    "param",
    "state",
    "input",
    "let",
    "force",
    "der(w)",
    "force_left",
    "force_right",
    "fingerprint",
    "connect 1: 1 -> 2;",
    "group",
    "gain",
    "drives",
    "mass",
    "node",
    "element",
    "output",
    "between",
    "fixed",
    "port",
    "steady",
    "tunable",
    "import \"lib/haeufle2014.cell\";",
    "import \"missing.cell\";",
    "0",
    "1",
    "-1",
    "1e308",
    "-1e308",
    "4.9e-324",
    "1e-320",
    "1e999",
    "0.0",
    "NaN",
    "inf",
    "18446744073709551616",
    "99999999999999999999",
    "xL",
    "xR",
    "vL",
    "vR",
    "t",
    "sqrt(-1)",
    "ln(0)",
    "1/0",
    "exp(1000)",
    "delay(w, 0.01)",
    "delay(w, 0)",
    "if(xR < 0, 1, 2)",
    "min(1)",
    "max(1, 2, 3)",
    "FFFFFFFF",
    "# | 1 ; 1 | #",
    "[# | 3 | 1 ; 2 | 1 | #]",
    "\u{0}",
    "é",
    "//",
    "/*",
    "*/",
    "\"",
];

/// One mutation of `text`: token swaps, deletions and insertions, duplicated or truncated
/// spans, numbers replaced by extreme ones, a byte flipped (kept UTF-8 as a string; bad
/// bytes are tested elsewhere), a fingerprint stretched.
pub fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut s: Vec<char> = text.chars().collect();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let n = s.len().max(1);
        let at = rng.below(n).min(s.len());
        match rng.below(9) {
            0 => {
                // delete a span
                let len = 1 + rng.below(12);
                let end = (at + len).min(s.len());
                s.drain(at..end);
            }
            1 => {
                let tok = rng.pick(TOKENS);
                let ins: Vec<char> = format!(" {tok} ").chars().collect();
                s.splice(at..at, ins);
            }
            2 => {
                // duplicate a span
                let len = 1 + rng.below(80);
                let end = (at + len).min(s.len());
                let dup: Vec<char> = s[at..end].to_vec();
                s.splice(at..at, dup);
            }
            3 => s.truncate(at),
            4 => {
                // replace the number at or after `at`
                if let Some(p) = (at..s.len()).find(|&i| s[i].is_ascii_digit()) {
                    let end = (p..s.len())
                        .find(|&i| !(s[i].is_ascii_alphanumeric() || s[i] == '.' || s[i] == '-'))
                        .unwrap_or(s.len());
                    let num = rng.pick(&["0", "1e308", "4.9e-324", "-3", "1e-320", "7", "1e400"]);
                    s.splice(p..end, num.chars());
                }
            }
            5 => {
                if at < s.len() {
                    s[at] = *rng.pick(&['{', '}', ';', '(', ')', '|', ',', '=', 'x', '0', ' ']);
                }
            }
            6 => {
                // swap two spans of words
                let b = rng.below(n).min(s.len());
                let (lo, hi) = (at.min(b), at.max(b));
                if hi > lo + 2 {
                    s[lo..hi].reverse();
                }
            }
            7 => {
                // stretch a hex mask or a count inside a fingerprint
                let t: String = s.iter().collect();
                if let Some(p) = t.find("fingerprint") {
                    let tail: String = t[p..].chars().take(40).collect();
                    if let Some(q) = tail.find('|') {
                        let pos = t[..p].chars().count() + tail[..q].chars().count() + 1;
                        let width = 1 + rng.below(3000);
                        let digits: String =
                            (0..width).map(|_| *rng.pick(&['1', 'F', '0'])).collect();
                        s.splice(pos..pos, format!(" {digits} ").chars());
                    }
                }
            }
            _ => {
                // splice in a generated item
                let item = generate(rng);
                s.splice(at..at, item.chars());
            }
        }
    }
    s.into_iter().collect()
}

/// A model from the grammar: one to three cell types with params, inputs, states, lets and
/// equations over random expressions, and an array of them (a fingerprint, or `connect`
/// lines), sometimes a system with loads.
pub fn generate(rng: &mut Rng) -> String {
    let mut out = String::new();
    let ncells = 1 + rng.below(3);
    for c in 0..ncells {
        let np = rng.below(4);
        let ns = rng.below(3);
        let ni = rng.below(3);
        let mut names: Vec<String> = vec!["xL".into(), "xR".into(), "vL".into(), "vR".into()];
        out.push_str(&format!("cell C{c} {{\n"));
        for p in 0..np {
            out.push_str(&format!("    param p{p} = {};\n", number(rng)));
            names.push(format!("p{p}"));
        }
        if ni > 0 {
            let list: Vec<String> = (0..ni).map(|i| format!("u{i}")).collect();
            out.push_str(&format!("    input {};\n", list.join(", ")));
            names.extend(list);
        }
        for q in 0..ns {
            let steady = if rng.chance(10) { " steady" } else { "" };
            out.push_str(&format!("    state w{q} = {}{steady};\n", number(rng)));
            names.push(format!("w{q}"));
        }
        if rng.chance(40) {
            out.push_str(&format!("    let l0 = {};\n", expr(rng, &names, 3)));
            names.push("l0".into());
        }
        if rng.chance(80) {
            out.push_str(&format!("    force = {};\n", expr(rng, &names, 4)));
        } else {
            out.push_str(&format!("    force_left = {};\n", expr(rng, &names, 3)));
            out.push_str(&format!("    force_right = {};\n", expr(rng, &names, 3)));
        }
        for q in 0..ns {
            out.push_str(&format!("    der(w{q}) = {};\n", expr(rng, &names, 4)));
        }
        out.push_str("}\n");
    }
    let cell = format!("C{}", rng.below(ncells));
    let n = 1 + rng.below(6);
    out.push_str(&format!(
        "array A {{\n    cell = {cell};\n    mass = {};\n",
        number(rng)
    ));
    if rng.chance(60) {
        out.push_str(&format!("    fingerprint = [# | {} ; {n} | #];\n", mask(n)));
    } else {
        // a chain of cells, some in parallel
        let masses = 2 + rng.below(n);
        for k in 1..=n {
            let a = rng.below(masses - 1) + 1;
            let b = (a + 1 + rng.below(masses - a)).min(masses);
            out.push_str(&format!("    connect {k}: {a} -> {b};\n"));
        }
    }
    if rng.chance(40) {
        out.push_str(&format!("    group g = [1..{n}] gain {};\n", number(rng)));
    }
    out.push_str("}\n");
    if rng.chance(30) {
        out.push_str(&format!(
            "system S {{\n    node a fixed;\n    node b mass {};\n    element e = A between a b;\n    \
             element k = Spring(k = {}) between b a;\n    output x = b.x;\n}}\n",
            number(rng),
            number(rng)
        ));
    }
    out
}

fn mask(n: usize) -> String {
    let v: u64 = (1u64 << n) - 1;
    format!("{v:X}")
}

fn number(rng: &mut Rng) -> String {
    match rng.below(10) {
        0 => "0".into(),
        1 => rng
            .pick(&["1e308", "4.9e-324", "1e-320", "-1", "1e-9", "1e9"])
            .to_string(),
        _ => format!("{}.{}", rng.below(100), rng.below(1000)),
    }
}

fn expr(rng: &mut Rng, names: &[String], depth: usize) -> String {
    if depth == 0 || rng.chance(30) {
        return if rng.chance(60) {
            rng.pick(names).clone()
        } else {
            number(rng)
        };
    }
    let a = expr(rng, names, depth - 1);
    let b = expr(rng, names, depth - 1);
    match rng.below(12) {
        0 => format!("({a} + {b})"),
        1 => format!("({a} - {b})"),
        2 | 3 => format!("{a}*{b}"),
        4 => format!("{a}/({b})"),
        5 => format!("-{a}"),
        6 => format!(
            "{}({a})",
            rng.pick(&["exp", "ln", "sqrt", "sin", "cos", "tanh", "abs"])
        ),
        7 => format!("{}({a}, {b})", rng.pick(&["min", "max"])),
        8 => format!("if({a} < {b}, {a}, {b})"),
        9 => format!("({a})^2"),
        10 => format!("delay({a}, 0.0{})", 1 + rng.below(9)),
        _ => format!("{a} + {b}"),
    }
}

/// What one input did.
#[derive(Default, Debug, Clone)]
pub struct Outcome {
    /// It compiled without errors.
    pub compiled: bool,
    /// Models stamped, and simulated a few steps.
    pub stamped: usize,
    /// Emitted (Rust text, C files) of the first model stamped, for the compile sample.
    pub emitted: Option<(String, Vec<(String, String)>)>,
}

/// A finding: what went wrong, on which input.
#[derive(Debug, Clone)]
pub struct Finding {
    pub what: String,
    pub input: String,
}

pub(crate) fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<String>()
        .cloned()
        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "a panic".into())
}

/// Run `text` through every stage (imports relative to `dir`); a panic or a broken promise
/// is a [`Finding`].
pub fn run_one(text: &str, dir: &Path) -> Result<Outcome, Finding> {
    let finding = |what: String| Finding {
        what,
        input: text.to_string(),
    };
    catch_unwind(AssertUnwindSafe(|| stages(text, dir)))
        .map_err(|p| finding(format!("panic: {}", panic_text(p))))?
        .map_err(finding)
}

fn stages(text: &str, dir: &Path) -> Result<Outcome, String> {
    let mut out = Outcome::default();
    let c = cellc::driver::compile_str_in("fuzz.cell", text, dir, None);
    let rendered = c.render(false);
    if c.has_errors() {
        if !rendered.contains("error") {
            return Err("errors that render as nothing".into());
        }
        return Ok(out);
    }
    let Some(module) = &c.module else {
        return Err("no errors and no module".into());
    };
    out.compiled = true;
    let names: Vec<String> = module
        .arrays
        .iter()
        .map(|a| a.name.clone())
        .chain(module.systems.iter().map(|s| s.name.clone()))
        .take(4)
        .collect();
    for name in names {
        let ss = match cellc::stamp::stamp(module, &name) {
            Ok(ss) => ss,
            Err(e) => {
                if e.message.is_empty() {
                    return Err(format!(
                        "model `{name}`: a stamping error without a message"
                    ));
                }
                continue;
            }
        };
        for (m, mat) in [("A", &ss.a), ("B", &ss.b), ("C", &ss.c), ("D", &ss.d)] {
            if let Some(e) = mat.entries.iter().find(|e| !e.2.is_finite()) {
                return Err(format!("model `{name}`: {m}[{}][{}] = {}", e.0, e.1, e.2));
            }
        }
        out.stamped += 1;
        simulate_a_little(&ss);
        if out.emitted.is_none() && ss.states.len() <= 400 {
            let opts = Options {
                source: "fuzz.cell".into(),
                strategy: None,
                cs_step: 1e-4,
            };
            let rust = match cellc::driver::generate(
                &ss,
                Target::Rust {
                    runtime: "::cellarray",
                },
                &opts,
            ) {
                Generated::Rust(t) => t,
                _ => unreachable!("asked for Rust"),
            };
            let c_files = match cellc::driver::generate(&ss, Target::C, &opts) {
                Generated::C(f) => f,
                _ => unreachable!("asked for C"),
            };
            out.emitted = Some((rust, c_files));
        }
    }
    Ok(out)
}

/// A few RK4 steps with every input at 1 (divergence is an answer, not a finding).
fn simulate_a_little(ss: &cellarray::StateSpace) {
    let mut m = SparseModel::new(ss);
    let mut x = vec![0.0; m.n_states()];
    m.initial_state(&mut x);
    let mut rk = Rk4::new(m.n_states(), m.n_inputs());
    let mut inputs = |_t: f64, u: &mut [f64]| u.iter_mut().for_each(|v| *v = 1.0);
    for k in 0..20 {
        rk.step(&mut m, &mut inputs, k as f64 * 1e-4, &mut x, 1e-4);
        if x.iter().any(|v| !v.is_finite()) {
            break;
        }
    }
}

/// How a campaign runs.
pub struct Config {
    pub seed: u64,
    pub iterations: usize,
    /// Compile the emitted C of at most this many models with gcc.
    pub compile_c: usize,
    /// Type-check the emitted Rust of at most this many models (one `cargo check`).
    pub compile_rust: usize,
    /// Repository root (seeds, imports, the runtime for the Rust check).
    pub root: PathBuf,
    /// Scratch folder for the compile sample.
    pub work: PathBuf,
    /// Called after each input with (index, outcome so far) — for progress.
    pub progress: Option<Box<dyn FnMut(usize)>>,
}

/// A campaign's totals and findings.
#[derive(Default, Debug)]
pub struct Report {
    pub inputs: usize,
    pub compiled: usize,
    pub stamped: usize,
    pub c_compiled: usize,
    pub rust_checked: usize,
    pub findings: Vec<Finding>,
}

/// One model of the compile sample: its text, the emitted Rust, the emitted C files.
type Sample = (String, String, Vec<(String, String)>);

/// Run a campaign: alternately mutate a seed and generate from the grammar.
pub fn campaign(mut cfg: Config) -> Report {
    let seeds = seeds(&cfg.root);
    let dir = cfg.root.join("examples");
    let mut rng = Rng::new(cfg.seed);
    let mut report = Report::default();
    let mut sample: Vec<Sample> = Vec::new();
    // panics are findings: keep their messages off stderr
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for i in 0..cfg.iterations {
        let text = if seeds.is_empty() || rng.chance(30) {
            generate(&mut rng)
        } else {
            let (_, seed) = rng.pick(&seeds);
            mutate(&mut rng, seed)
        };
        report.inputs += 1;
        match run_one(&text, &dir) {
            Ok(o) => {
                report.compiled += o.compiled as usize;
                report.stamped += o.stamped;
                if let Some((rust, c_files)) = o.emitted {
                    if sample.len() < cfg.compile_c.max(cfg.compile_rust) && rng.chance(50) {
                        sample.push((text, rust, c_files));
                    }
                }
            }
            Err(f) => report.findings.push(f),
        }
        if let Some(p) = cfg.progress.as_mut() {
            p(i + 1);
        }
    }
    std::panic::set_hook(hook);
    let _ = std::fs::create_dir_all(&cfg.work);
    for (k, (model, _, c_files)) in sample.iter().take(cfg.compile_c).enumerate() {
        match compile_c(&cfg.work.join(format!("c{k}")), c_files) {
            Ok(()) => report.c_compiled += 1,
            Err(e) => report.findings.push(Finding {
                what: format!("gcc rejects the emitted C: {e}"),
                input: model.clone(),
            }),
        }
    }
    let rust: Vec<&String> = sample.iter().take(cfg.compile_rust).map(|s| &s.1).collect();
    if !rust.is_empty() {
        match check_rust(&cfg.root, &cfg.work.join("rust"), &rust) {
            Ok(()) => report.rust_checked += rust.len(),
            Err(e) => report.findings.push(Finding {
                what: format!("the emitted Rust does not type-check: {e}"),
                input: sample
                    .iter()
                    .take(cfg.compile_rust)
                    .map(|s| s.0.clone())
                    .collect::<Vec<_>>()
                    .join("\n// ----\n"),
            }),
        }
    }
    report
}

/// Compile the C files with gcc (C99, warnings on, no link).
fn compile_c(dir: &Path, files: &[(String, String)]) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    for (name, text) in files {
        std::fs::write(dir.join(name), text).map_err(|e| e.to_string())?;
    }
    for (name, _) in files.iter().filter(|f| f.0.ends_with(".c")) {
        let o = std::process::Command::new("gcc")
            .args(["-std=c99", "-Wall", "-c", "-o", "/dev/null"])
            .arg(dir.join(name))
            .output()
            .map_err(|e| format!("cannot run gcc: {e}"))?;
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr)
                .chars()
                .take(2000)
                .collect());
        }
    }
    Ok(())
}

/// `cargo check` a crate holding every module against the runtime (no default features).
fn check_rust(root: &Path, dir: &Path, modules: &[&String]) -> Result<(), String> {
    let src = dir.join("src");
    std::fs::create_dir_all(&src).map_err(|e| e.to_string())?;
    let runtime = root
        .join("runtime")
        .canonicalize()
        .map_err(|e| e.to_string())?;
    let manifest = format!(
        "[package]\nname = \"fuzz-check\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n\
         [dependencies]\ncellarray = {{ path = {:?}, default-features = false }}\n\n[workspace]\n",
        runtime.display().to_string()
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).map_err(|e| e.to_string())?;
    let _ = std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock"));
    let mut lib = String::from("#![allow(warnings)]\n");
    for (k, m) in modules.iter().enumerate() {
        std::fs::write(src.join(format!("m{k}.rs")), m).map_err(|e| e.to_string())?;
        lib.push_str(&format!("#[path = \"m{k}.rs\"]\npub mod m{k};\n"));
    }
    std::fs::write(src.join("lib.rs"), lib).map_err(|e| e.to_string())?;
    let o = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["check", "--offline", "--quiet"])
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", root.join("target/fuzz-check"))
        .output()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if o.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&o.stderr)
            .chars()
            .take(4000)
            .collect())
    }
}
