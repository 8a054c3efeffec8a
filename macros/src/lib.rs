//! `cellarray-macros`: the `cellarray!` proc macro, a thin shell over the `cellc` library.
//!
//! `cellarray!(file = "models/bench.cell", model = "Bench")` or
//! `cellarray!(source = r#"…"#, model = "Thesis6")` runs the pipeline of
//! `cellc emit --target rust` (`cellc::driver::emit`) and expands to that module's items.
//! This crate only parses its arguments and turns the result into tokens. It never
//! panics: a model error becomes `compile_error!` with the model's `file:line:col`, the
//! source line and a caret, next to the code the generator writes for an empty model of
//! the requested name, so that the user's code does not drown in follow-on errors. Use it
//! through the runtime: `cellarray::cellarray!`.

use cellc::diagnostics::plural;
use std::path::Path;

use cellc::codegen::{self, Options};
use cellc::driver::{self, EmitError, Input, Target};
use proc_macro2::{Span, TokenStream, TokenTree};
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token};

/// The implementation behind `cellarray::cellarray!`, which passes its own `$crate` path
/// first: `cellarray_impl!($crate; file = "…", model = "…")`.
#[proc_macro]
pub fn cellarray_impl(input: proc_macro::TokenStream) -> proc_macro::TokenStream {
    let input: TokenStream = input.into();
    // A bug in the compiler must not become a panic in the user's build.
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| expand(input))) {
        Ok(ts) => ts.into(),
        Err(_) => quote! {
            ::core::compile_error!("cellarray!: internal error in the cellc compiler (a bug; please report it with the model)");
        }
        .into(),
    }
}

enum Source {
    File(LitStr),
    Inline(LitStr),
}

struct Args {
    runtime: TokenStream,
    source: Source,
    model: LitStr,
    strategy: Option<LitStr>,
}

impl Parse for Args {
    fn parse(input: ParseStream) -> syn::Result<Args> {
        // the runtime path, up to `;`
        let mut runtime = TokenStream::new();
        while !input.peek(Token![;]) {
            if input.is_empty() {
                return Err(input.error("internal: expected the runtime path and `;`"));
            }
            let tt: TokenTree = input.parse()?;
            runtime.extend([tt]);
        }
        input.parse::<Token![;]>()?;
        let (mut source, mut model, mut strategy) = (None, None, None);
        let mut first = true;
        while !input.is_empty() {
            if !first {
                input.parse::<Token![,]>()?;
                if input.is_empty() {
                    break;
                }
            }
            first = false;
            let key: Ident = input.parse().map_err(|e| syn::Error::new(e.span(), "expected `file = \"…\"`, `source = \"…\"`, `model = \"…\"` or `strategy = \"…\"`"))?;
            input.parse::<Token![=]>()?;
            let value: LitStr = input.parse().map_err(|e| {
                syn::Error::new(e.span(), format!("`{key}` takes a string literal"))
            })?;
            match key.to_string().as_str() {
                "file" | "source" if source.is_some() => return Err(syn::Error::new(key.span(), "give either `file` or `source`, once")),
                "file" => source = Some(Source::File(value)),
                "source" => source = Some(Source::Inline(value)),
                "model" if model.is_some() => return Err(syn::Error::new(key.span(), "`model` is given twice")),
                "model" => model = Some(value),
                "strategy" => strategy = Some(value),
                other => {
                    return Err(syn::Error::new(
                        key.span(),
                        format!("unknown argument `{other}`; expected `file`, `source`, `model` or `strategy`"),
                    ))
                }
            }
        }
        let source = source.ok_or_else(|| {
            input.error("missing `file = \"path/to/model.cell\"` or `source = \"…\"`")
        })?;
        let model = model.ok_or_else(|| {
            input.error("missing `model = \"Name\"`: which array or system to embed")
        })?;
        Ok(Args {
            runtime,
            source,
            model,
            strategy,
        })
    }
}

/// `compile_error!(message)` at `span`, next to the placeholder of `model`: the code the
/// generator writes for an empty model of that name, so that uses of the model type-check
/// (with the same API as a real one) while the real error is shown.
fn error(span: Span, message: &str, model: &str, runtime: &TokenStream) -> TokenStream {
    let placeholder = match rust(&driver::placeholder(model, RUST, &Options::default())) {
        Ok(tokens) => substitute(tokens, runtime),
        Err(_) => TokenStream::new(),
    };
    quote::quote_spanned! {span=>
        ::core::compile_error!(#message);
        #placeholder
    }
}

/// The generator's output for [`RUST`] as tokens.
fn rust(generated: &driver::Generated) -> Result<TokenStream, proc_macro2::LexError> {
    match generated {
        driver::Generated::Rust(code) => code.parse(),
        _ => unreachable!("the Rust target writes Rust"),
    }
}

/// The Rust target, naming the runtime by a placeholder that [`substitute`] replaces.
const RUST: Target<'static> = Target::Rust {
    runtime: "__cellarray_rt",
};

fn expand(input: TokenStream) -> TokenStream {
    let args: Args = match syn::parse2(input) {
        Ok(a) => a,
        Err(e) => return e.to_compile_error(),
    };
    let model = args.model.value();
    let fail = |span: Span, message: &str| error(span, message, &model, &args.runtime);
    // an unknown strategy is reported once the model is known to be good
    let strategy = args
        .strategy
        .as_ref()
        .map(|lit| (lit.span(), codegen::parse_strategy(&lit.value())));
    let base = std::env::var_os("CARGO_MANIFEST_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_default();
    let (name, text, span, tracked) = match &args.source {
        Source::File(lit) => {
            let rel = lit.value();
            let path = base.join(&rel);
            match cellc::files::read_text(&path, cellc::driver::MAX_MODEL_BYTES, "a model file") {
                Ok(t) => (rel, t, lit.span(), Some(path)),
                Err(e) => {
                    return fail(
                        lit.span(),
                        &format!("cellarray!: cannot read `{rel}`: {} (paths are relative to the crate's Cargo.toml, CARGO_MANIFEST_DIR)", io_reason(&e)),
                    )
                }
            }
        }
        Source::Inline(lit) => ("<source>".to_string(), lit.value(), lit.span(), None),
    };
    let dir = match &tracked {
        Some(p) => p.parent().map(Path::to_path_buf).unwrap_or_default(),
        None => base,
    };
    let opts = Options {
        source: name.clone(),
        strategy: strategy
            .as_ref()
            .and_then(|(_, s)| s.clone().ok().flatten()),
        ..Default::default()
    };
    let input = Input::Text {
        name: &name,
        text: &text,
        dir: &dir,
        path: tracked.as_deref(),
    };
    let (c, result) = driver::emit(input, &model, RUST, &opts);
    let emitted = match result {
        Ok(emitted) => emitted,
        Err(e) => {
            let shown = c.render_error(&e, false);
            let message = match (&e, shown) {
                (EmitError::Source { count }, Some(shown)) => format!(
                    "cellarray!: the model has {count} error{}:\n\n{shown}",
                    plural(*count)
                ),
                (EmitError::Stamp(_), Some(shown)) => {
                    format!("cellarray!: model `{model}` cannot be stamped:\n\n{shown}")
                }
                (EmitError::Stamp(e), None) => format!("cellarray!: {e}"),
                (EmitError::Source { .. }, None) => unreachable!("source errors are shown"),
            };
            let span = match e {
                EmitError::Source { .. } => span,
                EmitError::Stamp(_) => args.model.span(),
            };
            return fail(span, &message);
        }
    };
    if let Some((span, Err(e))) = strategy {
        return fail(span, &format!("cellarray!: {e}"));
    }
    let body = match rust(&emitted.generated) {
        Ok(tokens) => substitute(tokens, &args.runtime),
        Err(e) => {
            return fail(
                span,
                &format!("cellarray!: internal error, generated code does not parse: {e}"),
            )
        }
    };
    // rebuild when the model file or any file it imports changes
    let imported = (1..c.sources.len())
        .map(|f| std::path::PathBuf::from(c.sources.name(f)))
        .filter(|p| p.is_absolute() && p.is_file());
    let track: Vec<TokenStream> = tracked
        .into_iter()
        .chain(imported)
        .map(|p| {
            let p = p.display().to_string();
            quote! { const _: &[u8] = ::core::include_bytes!(#p); }
        })
        .collect();
    quote! { #body #(#track)* }
}

/// The reason without the OS error number, so messages read the same everywhere.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}

/// Replace the placeholder identifier `__cellarray_rt` by the runtime path.
fn substitute(ts: TokenStream, runtime: &TokenStream) -> TokenStream {
    ts.into_iter()
        .flat_map(|tt| -> Vec<TokenTree> {
            match tt {
                TokenTree::Ident(ref i) if i == "__cellarray_rt" => {
                    runtime.clone().into_iter().collect()
                }
                TokenTree::Group(g) => {
                    let mut ng =
                        proc_macro2::Group::new(g.delimiter(), substitute(g.stream(), runtime));
                    ng.set_span(g.span());
                    vec![TokenTree::Group(ng)]
                }
                other => vec![other],
            }
        })
        .collect()
}
