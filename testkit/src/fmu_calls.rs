//! The C harness that makes FMI 2.0 calls on a generated FMU (`fmu_calls.c`, next to this
//! file): the calls an importer must not make, each checked for fmi2Error and its logged
//! message (`misuse`), and random call sequences checked call by call against the
//! standard's tables of the functions allowed in each state (`random SEED COUNT`). Built
//! around one FMU's C source with `gcc -std=c99 -Wall -Wextra -Wpedantic -Werror`.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The harness's source.
pub const SOURCE: &str = include_str!("fmu_calls.c");

/// Build the harness in `dir` around `fmu_source` (the FMU's one C file) whose C prefix is
/// `prefix`; `include` holds the FMI 2.0 headers (fmpy's `c-code`), `has_delays` says the
/// model has delay lines (its param 0 is then taken for a delay time). The executable, or
/// gcc's messages.
pub fn build(
    include: &Path,
    dir: &Path,
    prefix: &str,
    fmu_source: &str,
    has_delays: bool,
) -> Result<PathBuf, String> {
    std::fs::create_dir_all(dir).map_err(|e| e.to_string())?;
    let fmu = dir.join(format!("{prefix}.c"));
    let harness = dir.join("fmu_calls.c");
    std::fs::write(&fmu, fmu_source).map_err(|e| e.to_string())?;
    std::fs::write(&harness, SOURCE).map_err(|e| e.to_string())?;
    let exe = dir.join("fmu_calls");
    let up = prefix.to_uppercase();
    let mut gcc = Command::new("gcc");
    if has_delays {
        gcc.arg("-DFMU_N_DELAYS=1");
    }
    let out = gcc
        .args([
            "-std=c99",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
        ])
        .arg(format!("-DFMU_SOURCE=\"{}\"", fmu.display()))
        .arg(format!("-DFMU_MODEL={prefix}_model"))
        .arg(format!("-DFMU_INIT={prefix}_init"))
        .arg(format!("-DFMU_SET_PARAM_AT={prefix}_set_param_at"))
        .arg(format!("-DFMU_DEFAULT_0={prefix}_param_defaults[0]"))
        .arg(format!("-DFMU_NP={up}_N_PARAMS"))
        .arg("-I")
        .arg(include)
        .arg(&harness)
        .arg("-lm")
        .arg("-o")
        .arg(&exe)
        .output()
        .map_err(|e| format!("cannot run gcc: {e}"))?;
    if !out.status.success() || !out.stderr.is_empty() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    Ok(exe)
}

/// Run the harness with `args`: its report (`ok …`), or what it printed when a check failed.
pub fn run(exe: &Path, args: &[&str]) -> Result<String, String> {
    let out = Command::new(exe)
        .args(args)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if out.status.success() && text.starts_with("ok ") {
        Ok(text)
    } else {
        Err(format!("{text}{}", String::from_utf8_lossy(&out.stderr)))
    }
}
