//! The language server's latency on a 10,000-cell model (`runtime/benches/models/big10000.cell`):
//! the time from a `didChange` of the whole text to its `publishDiagnostics`, the server a
//! running `cellc lsp` subprocess driven over its pipes, against, in the same run,
//! `cellc check` of the same file (a process that compiles and stamps it).
//!
//! `cargo bench -p cellc-cli --bench lsp`
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "../tests/support/lsp_client.rs"]
mod lsp_client;

use std::path::PathBuf;
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion};
use lsp_types::Url;
use serde_json::json;

fn bench(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_cellc"));
    let file = root
        .join("runtime/benches/models/big10000.cell")
        .canonicalize()
        .expect("the model");
    let text = std::fs::read_to_string(&file).expect("the model");
    let uri = Url::from_file_path(&file).expect("a file URI");

    let mut g = c.benchmark_group("lsp_big10000");
    g.sample_size(10);
    g.bench_function("cellc check (baseline)", |b| {
        b.iter(|| {
            let o = Command::new(&exe)
                .arg("check")
                .arg(&file)
                .output()
                .expect("cellc check");
            assert!(o.status.success());
        })
    });

    let mut server = lsp_client::Client::start(&exe, &root);
    server.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    server.notify("initialized", json!({}));
    server.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "cell", "version": 1, "text": text}}),
    );
    assert!(server.diagnostics_for(&uri).is_empty());
    let edited = format!("{text}\n// an edit\n");
    let mut version = 1;
    g.bench_function("didChange to publishDiagnostics", |b| {
        b.iter(|| {
            version += 1;
            let t = if version % 2 == 0 { &edited } else { &text };
            server.change(&uri, version, t);
            assert!(server.diagnostics_for(&uri).is_empty());
        })
    });
    g.finish();
    server.request("shutdown", serde_json::Value::Null);
    server.notify("exit", serde_json::Value::Null);
    let _ = server.child.wait();
}

criterion_group!(benches, bench);
criterion_main!(benches);
