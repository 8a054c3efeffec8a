//! Random FMI 2.0 call sequences on the FMUs of generated models: each model that stamps is
//! emitted as an FMU, the C harness of `testkit::fmu_calls` is built around its source, and
//! random sequences of calls (both interfaces, every state) are checked call by call against
//! the standard's tables of the functions allowed in each state. A call the table allows
//! that fails, or one it forbids that succeeds or logs nothing, is a finding.

use std::path::Path;

use cellc::codegen::{self, Options};

use crate::{generate, Finding, Rng};

/// How many models were checked and how many call sequences each.
#[derive(Debug, Default)]
pub struct FmiRun {
    pub models: usize,
    pub sequences: usize,
}

/// The FMUs of `models` generated models (stream `seed`), `per_model` random call sequences
/// each; `include` holds the FMI 2.0 headers, `work` is scratch space.
pub fn sequences(
    include: &Path,
    work: &Path,
    seed: u64,
    models: usize,
    per_model: usize,
) -> Result<FmiRun, Finding> {
    let mut rng = Rng::new(seed);
    let mut run = FmiRun::default();
    let mut tries = 0;
    while run.models < models && tries < 200 * models.max(1) {
        tries += 1;
        let text = generate(&mut rng);
        let Some(ss) = stamped(&text) else { continue };
        let finding = |what: String| Finding {
            what,
            input: text.clone(),
        };
        let o = Options {
            source: "fuzz.cell".into(),
            strategy: None,
            cs_step: 1e-4,
        };
        let source = codegen::fmu::source(&ss, &o, o.strategy_for(&ss));
        let prefix = codegen::c::prefix(&ss);
        let dir = work.join(format!("fmi{}", run.models));
        let exe = testkit::fmu_calls::build(include, &dir, &prefix, &source, !ss.delays.is_empty())
            .map_err(|e| finding(format!("the FMI call harness does not build: {e}")))?;
        let seq_seed = rng.next_u64() % 1_000_000_007;
        testkit::fmu_calls::run(
            &exe,
            &["random", &seq_seed.to_string(), &per_model.to_string()],
        )
        .map_err(|e| {
            finding(format!(
                "an FMI call sequence broke the standard's table: {e}"
            ))
        })?;
        let _ = std::fs::remove_dir_all(&dir);
        run.models += 1;
        run.sequences += per_model;
    }
    Ok(run)
}

/// The first model of `text` that compiles and stamps, with at most 50 states.
fn stamped(text: &str) -> Option<cellc::stamp::StateSpace> {
    let c = cellc::driver::compile_str_in("fuzz.cell", text, Path::new("."), None);
    let module = c.module.as_ref().filter(|_| !c.has_errors())?;
    let names = module
        .arrays
        .iter()
        .map(|a| a.name.clone())
        .chain(module.systems.iter().map(|s| s.name.clone()));
    for name in names {
        if let Ok(ss) = cellc::stamp::stamp(module, &name) {
            if ss.states.len() <= 50 {
                return Some(ss);
            }
        }
    }
    None
}
