//! `cellarray-macros`: the `cellarray!` proc macro, a thin shell over the `cellc` library.
//!
//! `cellarray!(file = "models/bench.cell", model = "Bench")` or
//! `cellarray!(source = r#"…"#, model = "Thesis6")` compiles the model with the same entry
//! points as `cellc emit --target rust` and expands to that module's items. It never
//! panics: a model error becomes `compile_error!` with the model's `file:line:col`, the
//! source line and a caret, next to a placeholder struct so that the user's code does not
//! drown in follow-on errors. Use it through the runtime: `cellarray::cellarray!`.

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

/// A struct of the model's name with the common API, so uses of it type-check while the
/// real error is shown.
fn placeholder(name: &str) -> TokenStream {
    let Ok(ident) = syn::parse_str::<Ident>(name) else {
        return TokenStream::new();
    };
    quote! {
        #[allow(dead_code, unused_variables)]
        pub struct #ident { pub t: f64, pub x: ::std::vec::Vec<f64>, pub u: ::std::vec::Vec<f64> }
        #[allow(dead_code, unused_variables)]
        impl #ident {
            pub fn new() -> #ident { ::core::unimplemented!() }
            pub fn set_input(&mut self, name: &str, value: f64) {}
            pub fn output(&mut self, name: &str) -> f64 { 0.0 }
            pub fn step_rk4(&mut self, h: f64) {}
            pub fn step_trapezoid(&mut self, h: f64) {}
        }
    }
}

fn error(span: Span, message: &str, model: &str) -> TokenStream {
    let ph = placeholder(model);
    quote::quote_spanned! {span=>
        ::core::compile_error!(#message);
        #ph
    }
}

fn expand(input: TokenStream) -> TokenStream {
    let args: Args = match syn::parse2(input) {
        Ok(a) => a,
        Err(e) => return e.to_compile_error(),
    };
    let model = args.model.value();
    let (name, text, span, tracked) = match &args.source {
        Source::File(lit) => {
            let rel = lit.value();
            let base = std::env::var_os("CARGO_MANIFEST_DIR")
                .map(std::path::PathBuf::from)
                .unwrap_or_default();
            let path = base.join(&rel);
            match std::fs::read_to_string(&path) {
                Ok(t) => (rel.clone(), t, lit.span(), Some(path)),
                Err(e) => {
                    return error(
                        lit.span(),
                        &format!("cellarray!: cannot read `{rel}`: {} (paths are relative to the crate's Cargo.toml, CARGO_MANIFEST_DIR)", io_reason(&e)),
                        &model,
                    )
                }
            }
        }
        Source::Inline(lit) => ("<source>".to_string(), lit.value(), lit.span(), None),
    };
    let dir = match &tracked {
        Some(p) => p
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default(),
        None => std::env::var_os("CARGO_MANIFEST_DIR")
            .map(std::path::PathBuf::from)
            .unwrap_or_default(),
    };
    let c = cellc::driver::compile_str_in(&name, &text, &dir, tracked.as_deref());
    if c.has_errors() || c.model.is_none() {
        let rendered = c.render(false);
        let n = c.errors().count();
        return error(
            span,
            &format!(
                "cellarray!: the model has {n} error{}:\n\n{rendered}",
                if n == 1 { "" } else { "s" }
            ),
            &model,
        );
    }
    let m = c.model.as_ref().expect("checked");
    let ss = match cellc::stamp::stamp(m, &model) {
        Ok(ss) => ss,
        Err(e) => {
            let message = match &e.diagnostic {
                // one place in the source caused it: show that place
                Some(d) => format!(
                    "cellarray!: model `{model}` cannot be stamped:\n\n{}",
                    c.sources.render(std::slice::from_ref(d), false)
                ),
                None => format!("cellarray!: {e}"),
            };
            return error(args.model.span(), &message, &model);
        }
    };
    let strategy = match args.strategy.as_ref().map(LitStr::value).as_deref() {
        None | Some("auto") => None,
        Some("inline") => Some(cellc::codegen::Strategy::Inline),
        Some("csr") => Some(cellc::codegen::Strategy::Csr),
        Some("cells") => Some(cellc::codegen::Strategy::Cells),
        Some(other) => {
            let s = args.strategy.as_ref().expect("present").span();
            return error(
                s,
                &format!(
                    "cellarray!: unknown strategy `{other}`; use \"auto\", \"inline\", \"csr\" or \"cells\""
                ),
                &model,
            );
        }
    };
    let opts = cellc::codegen::Options {
        source: name.clone(),
        strategy,
        ..Default::default()
    };
    let code = cellc::codegen::rust::emit_with_runtime(
        &ss,
        &opts,
        opts.strategy_for(&ss),
        "__cellarray_rt",
    );
    let tokens: TokenStream = match code.parse() {
        Ok(t) => t,
        Err(e) => {
            return error(
                span,
                &format!("cellarray!: internal error, generated code does not parse: {e}"),
                &model,
            )
        }
    };
    let body = substitute(tokens, &args.runtime);
    // rebuild when the model file or any file it imports changes
    let imported = (1..c.sources.len())
        .map(|f| std::path::PathBuf::from(c.sources.name(f)))
        .filter(|p| p.is_absolute() && p.is_file());
    let track: Vec<proc_macro2::TokenStream> = tracked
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
