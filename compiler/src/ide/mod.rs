//! What an editor asks of a model, as data with byte spans (the language server `cellc lsp`
//! turns it into the protocol's form): every name's definition and uses across a file and
//! its imports ([`index`]), the outline, hover text and completions ([`query`]), all over an
//! [`Analysis`] of one text. It works on the AST of whatever parsed, so a file with errors
//! still has them for its good parts.

pub mod index;
pub mod query;

use std::path::{Path, PathBuf};

pub use index::{Def, Index, SymbolKind, Use};
pub use query::{completions, hover, Completion, CompletionKind};

use crate::diagnostics::{Diagnostic, FileId};
use crate::driver::{compile, Compilation, Input, MAX_MODEL_BYTES};

/// One text compiled (with its imports, read from disk) and indexed. File 0 of
/// `compilation.sources` is the text; the imported files follow, named by their paths.
pub struct Analysis {
    pub compilation: Compilation,
    pub index: Index,
    /// The folder of file 0 (imports are relative to it).
    pub dir: PathBuf,
}

impl Analysis {
    /// Compile and index `text`, shown as `name`, its imports relative to `dir`.
    /// A text over [`MAX_MODEL_BYTES`] (the limit of a model file) is not analysed: its
    /// one diagnostic (E0003) says so.
    pub fn new(name: &str, text: &str, dir: &Path, path: Option<&Path>) -> Analysis {
        let too_long = text.len() as u64 > MAX_MODEL_BYTES;
        let mut compilation = compile(Input::Text {
            name,
            text: if too_long { "" } else { text },
            dir,
            path,
        });
        if too_long {
            compilation.diagnostics.push(Diagnostic::error(
                "E0003",
                format!(
                    "{name} has {} bytes, more than a model file may have ({} MiB); it is not analysed",
                    text.len(),
                    MAX_MODEL_BYTES >> 20
                ),
            ));
        }
        let sources = &compilation.sources;
        let parsed: Vec<(FileId, crate::ast::File)> = (0..sources.len())
            .filter(|&id| sources.name(id) != "<prelude>")
            .map(|id| (id, crate::syntax::parse_file(id, sources.text(id)).0))
            .collect();
        let files: Vec<(FileId, &crate::ast::File)> =
            parsed.iter().map(|(id, f)| (*id, f)).collect();
        let dir_of = |id: FileId| match id {
            0 => dir.to_path_buf(),
            _ => Path::new(sources.name(id))
                .parent()
                .map_or_else(PathBuf::new, Path::to_path_buf),
        };
        let index = Index::build(&files, |from, path| {
            let wanted = dir_of(from).join(path).display().to_string();
            (1..sources.len()).find(|&id| sources.name(id) == wanted)
        });
        Analysis {
            compilation,
            index,
            dir: dir.to_path_buf(),
        }
    }

    /// The path of file `id` on disk (`None` for file 0, the text itself).
    pub fn path_of(&self, id: FileId) -> Option<PathBuf> {
        (id != 0).then(|| PathBuf::from(self.compilation.sources.name(id)))
    }
}
