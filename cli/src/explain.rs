//! `cellc explain CODE`: an error code's entry in the catalogue
//! (`cellc::diagnostics::catalogue`), as `rustc --explain` prints one; `--list` lists every
//! code with its title (`--markdown`: the README's table).

use std::io::Write;

use cellc::diagnostics::catalogue::{self, Entry};

use crate::common::{Failure, Outcome};

pub const HELP: &str = "Examples:\n  cellc explain E0250\n  cellc explain --list\n\n\
                        Prints what the code means, how to fix it and a model that raises it, \
                        and exits 0;\nan unknown code exits 1.";

#[derive(clap::Args)]
pub struct ExplainArgs {
    /// The code, e.g. E0250 (as `error[E0250]` shows it).
    #[arg(required_unless_present = "list", conflicts_with = "list")]
    pub code: Option<String>,
    /// List every code with its title.
    #[arg(long)]
    pub list: bool,
    /// With `--list`: as a Markdown table (the README's).
    #[arg(long, requires = "list")]
    pub markdown: bool,
}

pub fn run(args: ExplainArgs) -> Outcome {
    let mut out = crate::stdio::stdout();
    if args.list {
        let text = if args.markdown {
            catalogue::markdown_table()
        } else {
            catalogue::entries()
                .map(|e| format!("{}  {}\n", e.code, e.title))
                .collect()
        };
        let _ = out.write_all(text.as_bytes());
        return Ok(());
    }
    let code = args.code.unwrap_or_default();
    let Some(e) = catalogue::lookup(&code) else {
        eprintln!("error: `{code}` is not an error code of cellc");
        match catalogue::nearest(&code) {
            Some(n) => eprintln!("help: did you mean {} ({})?", n.code, n.title),
            None => eprintln!("help: `cellc explain --list` lists every code"),
        }
        return Err(Failure::User);
    };
    let _ = out.write_all(entry_text(e).as_bytes());
    Ok(())
}

/// An entry as `cellc explain` prints it.
fn entry_text(e: &Entry) -> String {
    let kind = if e.is_warning() { "warning" } else { "error" };
    let mut s = format!(
        "{kind}[{}]: {}\n\n{}\n",
        e.code,
        e.title,
        wrap(e.explanation, 80)
    );
    match (e.example, e.raised_by) {
        (Some(example), _) => {
            s.push_str(&format!("\nA model that raises {}:\n\n", e.code));
            for line in example.lines() {
                s.push_str(&format!("    {line}\n"));
            }
        }
        (None, Some(by)) => {
            let said = format!("No model text raises it: it comes from {by}.");
            s.push_str(&format!("\n{}\n", wrap(&said, 80)));
        }
        (None, None) => {}
    }
    s
}

/// `text` with its words wrapped into lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> String {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    lines.push(line);
    lines.join("\n")
}
