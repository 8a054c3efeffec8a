//! Entry points shared by the CLI, the Python package and the proc macro: read a file or a
//! string, parse, check, and hand back the checked module with every diagnostic and the
//! sources to render them; [`load`] (compile → stamp), what every command on one model starts
//! from, with its failures worded once ([`Compilation::failure_text`], [`stamp_failure`],
//! [`summary`]); and [`emit`], the one pipeline behind `cellc emit` and `cellarray!`
//! (compile → stamp → generate), whose located part [`Compilation::render_error`] renders.

use std::path::Path;

use cellarray_kernel::files::FileId;
use cellarray_kernel::StateSpace;

use crate::codegen::{self, Options};
use crate::diagnostics::{Diagnostic, Located, SourceMap};
use crate::ir::Module;
use crate::stamp::StampError;
use crate::topology::Fingerprint;

/// The result of compiling one model file.
pub struct Compilation {
    pub sources: SourceMap,
    /// The checked module, when there were no errors (warnings allowed).
    pub module: Option<Module>,
    pub diagnostics: Vec<Diagnostic>,
}

impl Compilation {
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }
    /// All diagnostics rendered as a terminal shows them.
    pub fn render(&self, color: bool) -> String {
        self.sources.render(&self.diagnostics, color)
    }

    /// The diagnostics that matter to a command on model `model`, rendered: every error,
    /// and the warnings that are about no model in particular, about `model`, or about an
    /// array that system `model` holds; not the warnings about the file's other models.
    /// With errors, or without a checked module, the same as [`Compilation::render`].
    pub fn render_for(&self, model: &str, color: bool) -> String {
        let Some(module) = self.module.as_ref().filter(|_| !self.has_errors()) else {
            return self.render(color);
        };
        let mut relevant = vec![model];
        if let Some(sys) = module.system(model) {
            for e in &sys.elements {
                if let crate::ir::ElementKind::Array(id) = &e.kind {
                    relevant.push(module.arrays[*id].name.as_str());
                }
            }
        }
        let shown: Vec<Diagnostic> = self
            .diagnostics
            .iter()
            .filter(|d| d.is_error() || d.model.as_deref().is_none_or(|m| relevant.contains(&m)))
            .cloned()
            .collect();
        self.sources.render(&shown, color)
    }

    /// The warnings that matter to a command on model `model` ([`Compilation::render_for`]),
    /// or nothing when there are none.
    pub fn warnings_for(&self, model: &str, color: bool) -> String {
        if self.diagnostics.is_empty() {
            String::new()
        } else {
            self.render_for(model, color)
        }
    }

    /// What a front end shows when [`load`] or [`emit`] of model `model` from the file shown
    /// as `shown` fails: for errors in the source, every diagnostic and the summary line
    /// ([`summary`]); for a stamping error, [`stamp_failure`]. The warnings shown before a
    /// stamping error are [`Compilation::warnings_for`]'s.
    pub fn failure_text(&self, e: &EmitError, shown: &str, model: &str, color: bool) -> String {
        match e {
            EmitError::Source { count } => {
                format!("{}{}\n", self.render(color), summary(shown, *count))
            }
            EmitError::Stamp(e) => stamp_failure(&self.sources, e, shown, model, color),
        }
    }

    /// The diagnostics behind a failure of [`load`] or [`emit`], located ([`Located`]):
    /// every diagnostic of the source (warnings too) for errors in it; the stamping error's
    /// one diagnostic, or its message with no place, for a model that cannot be stamped.
    pub fn failure_diagnostics(&self, e: &EmitError) -> Vec<Located> {
        match e {
            EmitError::Source { .. } => self
                .diagnostics
                .iter()
                .map(|d| self.sources.locate(d))
                .collect(),
            EmitError::Stamp(e) => match e.diagnostic.as_deref() {
                Some(d) => vec![self.sources.locate(d)],
                None => vec![Located {
                    severity: crate::diagnostics::Severity::Error,
                    code: None,
                    message: e.message.clone(),
                    file: None,
                    line: None,
                    column: None,
                    notes: Vec::new(),
                }],
            },
        }
    }

    /// What a failure of [`emit`] shows besides its one-line summary: for errors in the
    /// source, every diagnostic (warnings too); for a stamping error with one place in the
    /// source, its diagnostic. `None` for a stamping error with no such place: its
    /// message (`Display`) says it all.
    pub fn render_error(&self, e: &EmitError, color: bool) -> Option<String> {
        match e {
            EmitError::Source { .. } => Some(self.render(color)),
            EmitError::Stamp(e) => e
                .diagnostic
                .as_deref()
                .map(|d| self.sources.render(std::slice::from_ref(d), color)),
        }
    }
}

/// Where the text of a model comes from.
#[derive(Clone, Copy, Debug)]
pub enum Input<'a> {
    /// A file, read here; its imports are relative to its directory.
    File(&'a Path),
    /// Text already read: `name` is shown in diagnostics, imports are relative to `dir`,
    /// `path` is the file the text came from, if any (see [`compile_str_in`]).
    Text {
        name: &'a str,
        text: &'a str,
        dir: &'a Path,
        path: Option<&'a Path>,
    },
}

/// Which code generator writes the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target<'a> {
    /// One Rust module naming the runtime by `runtime` (`::cellarray` for a file; the macro
    /// passes a placeholder that it replaces with `$crate`).
    Rust { runtime: &'a str },
    /// A C99 header and source.
    C,
    /// An FMI 2.0 source FMU, zipped.
    #[cfg(feature = "fmu")]
    Fmu,
}

/// Generated code, by target.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Generated {
    Rust(String),
    /// `(file name, text)` of the header and the source.
    C(Vec<(String, String)>),
    /// The `.fmu` archive.
    #[cfg(feature = "fmu")]
    Fmu(Vec<u8>),
}

/// A model written out: the stamped model and its code.
#[derive(Clone, Debug)]
pub struct Emitted {
    pub state_space: StateSpace,
    pub generated: Generated,
}

/// Why [`emit`] wrote nothing. [`Compilation::render_error`] renders the located part;
/// each front end words the summary line.
#[derive(Clone, Debug)]
pub enum EmitError {
    /// The source has `count` errors.
    Source { count: usize },
    /// The model cannot be stamped.
    Stamp(StampError),
}

/// The summary line of a file with `count` errors: `error: FILE has N errors`.
pub fn summary(shown: &str, count: usize) -> String {
    format!(
        "error: {shown} has {count} error{}",
        crate::diagnostics::plural(count)
    )
}

/// What a front end shows for model `model` that cannot be stamped: its located diagnostic
/// and `error: FILE has 1 error (in model `M`)`, or `error: FILE: MESSAGE` when no one place
/// in the source is the cause. Ends with a newline.
pub fn stamp_failure(
    sources: &SourceMap,
    e: &StampError,
    shown: &str,
    model: &str,
    color: bool,
) -> String {
    match e.diagnostic.as_deref() {
        Some(d) => located_failure(sources, d, shown, model, color),
        None => format!("error: {shown}: {e}\n"),
    }
}

/// A located diagnostic about model `model` (a stamping, analysis or run failure) and
/// `error: FILE has 1 error (in model `M`)`. Ends with a newline.
pub fn located_failure(
    sources: &SourceMap,
    d: &Diagnostic,
    shown: &str,
    model: &str,
    color: bool,
) -> String {
    format!(
        "{}error: {shown} has 1 error (in model `{model}`)\n",
        sources.render(std::slice::from_ref(d), color)
    )
}

/// Compile and stamp model `model`: what every command on one model starts from. The
/// compilation comes back either way, for its diagnostics (warnings too) and the sources
/// they point into.
pub fn load(input: Input<'_>, model: &str) -> (Compilation, Result<StateSpace, EmitError>) {
    load_with(input, model, &CompileOptions::default())
}

/// [`load`] with compile options other than the defaults.
pub fn load_with(
    input: Input<'_>,
    model: &str,
    compile: &CompileOptions,
) -> (Compilation, Result<StateSpace, EmitError>) {
    let c = compile_with(input, compile);
    let result = stamp_compiled(&c, model);
    (c, result)
}

/// Compile `input` (a file, or text already read) with its imports.
pub fn compile(input: Input<'_>) -> Compilation {
    compile_with(input, &CompileOptions::default())
}

/// [`compile`] with compile options other than the defaults.
pub fn compile_with(input: Input<'_>, compile: &CompileOptions) -> Compilation {
    match input {
        Input::File(path) => compile_file_with(path, compile),
        Input::Text {
            name,
            text,
            dir,
            path,
        } => compile_str_in_with(name, text, dir, path, compile),
    }
}

/// Stamp model `model` of a compilation ([`load`]'s second half).
pub fn stamp_compiled(c: &Compilation, model: &str) -> Result<StateSpace, EmitError> {
    match &c.module {
        Some(m) if !c.has_errors() => crate::stamp::stamp(m, model).map_err(EmitError::Stamp),
        _ => Err(EmitError::Source {
            count: c.errors().count(),
        }),
    }
}

/// Compile, stamp model `model` and write it with `target`'s generator: what `cellc emit`
/// and `cellarray!` both run. The compilation comes back either way, for its diagnostics
/// (warnings too) and the sources they point into.
pub fn emit(
    input: Input<'_>,
    model: &str,
    target: Target<'_>,
    opts: &Options,
) -> (Compilation, Result<Emitted, EmitError>) {
    emit_with(input, model, target, opts, &CompileOptions::default())
}

/// [`emit`] with compile options other than the defaults.
pub fn emit_with(
    input: Input<'_>,
    model: &str,
    target: Target<'_>,
    opts: &Options,
    compile: &CompileOptions,
) -> (Compilation, Result<Emitted, EmitError>) {
    let (c, result) = load_with(input, model, compile);
    let result = result.map(|ss| Emitted {
        generated: generate(&ss, target, opts),
        state_space: ss,
    });
    (c, result)
}

/// Run `target`'s generator on a stamped model.
pub fn generate(ss: &StateSpace, target: Target<'_>, opts: &Options) -> Generated {
    let strategy = opts.strategy_for(ss);
    match target {
        Target::Rust { runtime } => Generated::Rust(codegen::rust::emit_with_runtime(
            ss, opts, strategy, runtime,
        )),
        Target::C => Generated::C(codegen::c::emit(ss, opts, strategy)),
        #[cfg(feature = "fmu")]
        Target::Fmu => Generated::Fmu(codegen::fmu::emit(ss, opts, strategy)),
    }
}

/// What `target` generates for a model named `name` with no states, inputs, outputs or
/// params: the API every model has, from the same generator. The macro puts it next to a
/// compile error, so that the user's code still type-checks while the error is shown.
pub fn placeholder(name: &str, target: Target<'_>, opts: &Options) -> Generated {
    generate(&empty_model(name), target, opts)
}

/// A stamped model of this name with nothing in it.
fn empty_model(name: &str) -> StateSpace {
    StateSpace {
        model: name.to_string(),
        states: Vec::new(),
        inputs: Vec::new(),
        outputs: Vec::new(),
        n_controls: 0,
        a: Default::default(),
        b: Default::default(),
        c: Default::default(),
        d: Default::default(),
        x0: Vec::new(),
        nonlinear: Default::default(),
        structure: Default::default(),
        params: Vec::new(),
        mass_scales: Default::default(),
        delays: Vec::new(),
        delay_times: Default::default(),
        mechanism: Default::default(),
    }
}

/// Compile model text; `name` is the file name shown in diagnostics. Its imports are
/// resolved relative to the current directory.
pub fn compile_str(name: &str, text: &str) -> Compilation {
    compile_str_in(name, text, Path::new("."), None)
}

/// How a file is compiled: the limits that keep a small file from standing for a model
/// too large for memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CompileOptions {
    /// The most cells and masses an array or system may expand to, every macro-cell
    /// expanded (E0130); [`crate::sema::size::MAX_CELLS`] by default.
    pub max_cells: u64,
}

impl Default for CompileOptions {
    fn default() -> Self {
        CompileOptions {
            max_cells: crate::sema::size::MAX_CELLS,
        }
    }
}

/// Compile model text whose imports are relative to `dir`; `path` is the file the text
/// came from, if any (so that importing it again is a no-op).
pub fn compile_str_in(name: &str, text: &str, dir: &Path, path: Option<&Path>) -> Compilation {
    compile_str_in_with(name, text, dir, path, &CompileOptions::default())
}

/// [`compile_str_in`] with options other than the defaults.
pub fn compile_str_in_with(
    name: &str,
    text: &str,
    dir: &Path,
    path: Option<&Path>,
    opts: &CompileOptions,
) -> Compilation {
    let mut sources = SourceMap::new();
    let file = sources.add(name, text);
    let (mut ast, mut diagnostics) = crate::syntax::parse_file(file, text);
    let mut seen: Vec<FileId> = path
        .and_then(|p| cellarray_kernel::files::identity(p).ok())
        .into_iter()
        .collect();
    let imports = std::mem::take(&mut ast.imports);
    let mut imported = Vec::new();
    for (path, span) in imports {
        import(
            &dir.join(&path),
            span,
            &mut sources,
            &mut seen,
            &mut imported,
            &mut ast.broken,
            &mut diagnostics,
        );
    }
    imported.append(&mut ast.items);
    ast.items = imported;
    let prelude_file = sources.add("<prelude>", crate::sema::PRELUDE);
    let (prelude, _) = crate::syntax::parse_file(prelude_file, crate::sema::PRELUDE);
    let (module, mut more) = crate::sema::check(&ast, &prelude, opts.max_cells);
    diagnostics.append(&mut more);
    diagnostics.extend(generated_names(&module));
    let ok = !diagnostics.iter().any(Diagnostic::is_error);
    Compilation {
        sources,
        module: ok.then_some(module),
        diagnostics,
    }
}

/// The most characters the C name of a model may have: its C and FMU files and every C
/// identifier of its API start with it (`thesis6.h`, `thesis6_step_rk4`).
pub const MAX_C_NAME: usize = 64;

/// E0121 for each model (array or system) whose generated files and C identifiers cannot
/// be named after it: a C name longer than [`MAX_C_NAME`], or the same C name as an
/// earlier model of the file (`__x` and `x` would overwrite each other's files).
fn generated_names(module: &Module) -> Vec<Diagnostic> {
    let models = module
        .arrays
        .iter()
        .map(|a| (&a.name, a.span))
        .chain(module.systems.iter().map(|s| (&s.name, s.span)));
    let mut seen: Vec<(String, &String, crate::diagnostics::Span)> = Vec::new();
    let mut diags = Vec::new();
    for (name, span) in models {
        let c = codegen::names::mangle(name).to_lowercase();
        if c.chars().count() > MAX_C_NAME {
            diags.push(
                Diagnostic::error(
                    "E0121",
                    format!(
                        "the model name is {} characters long; its C name may have at most                          {MAX_C_NAME}",
                        name.chars().count()
                    ),
                )
                .at(span, "named here")
                .help("give the model a shorter name (its generated files are named after it)"),
            );
        } else if let Some((_, first, at)) = seen.iter().find(|(other, ..)| *other == c) {
            diags.push(
                Diagnostic::error(
                    "E0121",
                    format!("`{name}` and `{first}` have the same C name `{c}`"),
                )
                .at(span, format!("its files would be `{c}.h` and `{c}.c`"))
                .also(*at, "the other model of that C name")
                .help(
                    "rename one of them: letters, digits and single underscores keep names apart",
                ),
            );
        } else {
            seen.push((c, name, span));
        }
    }
    diags
}

/// Read, parse and add the items of an imported file (and, first, of its own imports) to
/// `items`. A file already read is skipped, so diamonds and cycles are harmless.
fn import(
    path: &Path,
    from: crate::diagnostics::Span,
    sources: &mut SourceMap,
    seen: &mut Vec<FileId>,
    items: &mut Vec<crate::syntax::ast::Item>,
    broken: &mut Vec<String>,
    diags: &mut Vec<Diagnostic>,
) {
    let shown = path.display().to_string();
    // a file, however named (`/dev/stdin` for a pipe has no canonical path)
    let canonical = match cellarray_kernel::files::identity(path) {
        Ok(c) => c,
        Err(e) => {
            diags.push(
                Diagnostic::error("E0005", format!("cannot import {shown}: {e}"))
                    .at(from, "imported here")
                    .help("the path is relative to the importing file"),
            );
            return;
        }
    };
    if seen.contains(&canonical) {
        return;
    }
    seen.push(canonical);
    let text = match read_source(path).map(String::from_utf8) {
        Ok(Ok(text)) => text,
        Ok(Err(e)) => {
            let (lossy, d) = not_utf8(&shown, e);
            let file = sources.add(shown.clone(), lossy);
            diags.push(
                Diagnostic::error("E0005", format!("cannot import {shown}: {}", d.0))
                    .at(from, "imported here")
                    .also(
                        crate::diagnostics::Span::new(file, d.1, d.1 + 1),
                        "not UTF-8",
                    )
                    .help("save the file as UTF-8 text"),
            );
            return;
        }
        Err(e) => {
            diags.push(
                Diagnostic::error("E0005", format!("cannot import {shown}: {e}"))
                    .at(from, "imported here"),
            );
            return;
        }
    };
    let file = sources.add(shown, text.clone());
    let (mut ast, mut more) = crate::syntax::parse_file(file, &text);
    diags.append(&mut more);
    let dir = path.parent().unwrap_or(Path::new("."));
    for (p, span) in std::mem::take(&mut ast.imports) {
        import(&dir.join(&p), span, sources, seen, items, broken, diags);
    }
    items.append(&mut ast.items);
    broken.append(&mut ast.broken);
}

/// Compile a model file from disk. A file that cannot be read is an error diagnostic.
/// Its imports are relative to its directory.
pub fn compile_file(path: &Path) -> Compilation {
    compile_file_with(path, &CompileOptions::default())
}

/// [`compile_file`] with options other than the defaults.
pub fn compile_file_with(path: &Path, opts: &CompileOptions) -> Compilation {
    let shown = path.display().to_string();
    match read_source(path) {
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(text) => {
                let dir = path.parent().unwrap_or(Path::new("."));
                compile_str_in_with(&shown, &text, dir, Some(path), opts)
            }
            Err(e) => {
                let (lossy, (message, at)) = not_utf8(&shown, e);
                let mut sources = SourceMap::new();
                let file = sources.add(shown.clone(), lossy);
                Compilation {
                    sources,
                    module: None,
                    diagnostics: vec![Diagnostic::error("E0003", message)
                        .at(crate::diagnostics::Span::new(file, at, at + 1), "not UTF-8")
                        .help("save the file as UTF-8 text")],
                }
            }
        },
        Err(e) => {
            let d = Diagnostic::error("E0003", format!("cannot read {shown}: {e}"));
            no_source(match e.kind() {
                std::io::ErrorKind::InvalidInput | std::io::ErrorKind::InvalidData => {
                    d.help("give a model file (`.cell` text)")
                }
                _ => d.help("check the path; it is relative to the current directory"),
            })
        }
    }
}

/// The most bytes a model file may have (16 MiB): a longer file is refused, not read on.
pub const MAX_MODEL_BYTES: u64 = 16 << 20;

/// The bytes of a model file: regular files, pipes and a terminal are read (up to
/// [`MAX_MODEL_BYTES`]); a directory or a device such as `/dev/zero` is refused before it
/// is read.
fn read_source(path: &Path) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut cellarray_kernel::files::open_limited(path, MAX_MODEL_BYTES, "a model file")?,
        &mut bytes,
    )?;
    Ok(bytes)
}

/// The text of a file that is not UTF-8 (invalid bytes replaced) and the error message with
/// the byte offset of the first invalid byte, which the replacement keeps in place.
fn not_utf8(shown: &str, e: std::string::FromUtf8Error) -> (String, (String, usize)) {
    let at = e.utf8_error().valid_up_to();
    let bytes = e.into_bytes();
    let before = String::from_utf8_lossy(&bytes[..at]);
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    let message = format!(
        "{shown}:{line}:{col}: not UTF-8 text (byte 0x{:02X} at line {line}, column {col})",
        bytes[at]
    );
    (String::from_utf8_lossy(&bytes).into_owned(), (message, at))
}

fn no_source(d: Diagnostic) -> Compilation {
    Compilation {
        sources: SourceMap::new(),
        module: None,
        diagnostics: vec![d],
    }
}

/// Parse and validate a fingerprint given as text (e.g. on the command line).
pub fn fingerprint_str(
    name: &str,
    text: &str,
) -> (SourceMap, Result<Fingerprint, Vec<Diagnostic>>) {
    let mut sources = SourceMap::new();
    let file = sources.add(name, text);
    let r = crate::syntax::parse_fingerprint(file, text)
        .map_err(|d| vec![d])
        .and_then(|ast| Fingerprint::from_ast(&ast));
    (sources, r)
}
