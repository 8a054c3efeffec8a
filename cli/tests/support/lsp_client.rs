//! A Language Server Protocol client for the tests and the benchmark of `cellc lsp`: it
//! starts the server as a subprocess and speaks JSON-RPC over its pipes. Included with
//! `#[path = "support/lsp_client.rs"] mod lsp_client;` (from a bench, `../tests/support/…`).
#![allow(dead_code)] // each user takes its own subset

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use lsp_types::Url;
use serde_json::{json, Value};

pub struct Client {
    pub child: Child,
    stdin: ChildStdin,
    inbox: Receiver<Value>,
    next_id: i64,
}

/// Read `Content-Length` framed messages from the server.
fn frames(out: impl Read + Send + 'static) -> Receiver<Value> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let mut r = BufReader::new(out);
        loop {
            let mut len = 0usize;
            loop {
                let mut line = String::new();
                if r.read_line(&mut line).unwrap_or(0) == 0 {
                    return;
                }
                let line = line.trim_end();
                if line.is_empty() {
                    break;
                }
                if let Some(v) = line.strip_prefix("Content-Length:") {
                    len = v.trim().parse().expect("a length");
                }
            }
            let mut body = vec![0; len];
            if r.read_exact(&mut body).is_err() {
                return;
            }
            if tx
                .send(serde_json::from_slice(&body).expect("the server sends JSON"))
                .is_err()
            {
                return;
            }
        }
    });
    rx
}

impl Client {
    /// Start `cellc lsp` (binary `exe`) in folder `dir`.
    pub fn start(exe: &Path, dir: &Path) -> Client {
        let mut child = Command::new(exe)
            .arg("lsp")
            .current_dir(dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("start cellc lsp");
        let stdin = child.stdin.take().expect("stdin");
        let inbox = frames(child.stdout.take().expect("stdout"));
        Client {
            child,
            stdin,
            inbox,
            next_id: 1,
        }
    }

    pub fn send_raw(&mut self, bytes: &[u8]) {
        self.stdin.write_all(bytes).expect("write to the server");
        self.stdin.flush().expect("flush");
    }

    pub fn send(&mut self, v: Value) {
        let body = v.to_string();
        self.send_raw(format!("Content-Length: {}\r\n\r\n{body}", body.len()).as_bytes());
    }

    pub fn next(&mut self) -> Value {
        self.inbox
            .recv_timeout(Duration::from_secs(120))
            .expect("an answer from the server")
    }

    /// Send request `method` and wait for its response (notifications on the way are
    /// dropped).
    pub fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        loop {
            let m = self.next();
            if m["id"] == json!(id) {
                return m;
            }
        }
    }

    pub fn notify(&mut self, method: &str, params: Value) {
        self.send(json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    /// The next diagnostics published for `uri`.
    pub fn diagnostics_for(&mut self, uri: &Url) -> Vec<Value> {
        loop {
            let m = self.next();
            if m["method"] == "textDocument/publishDiagnostics"
                && m["params"]["uri"] == uri.as_str()
            {
                return m["params"]["diagnostics"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default();
            }
        }
    }

    pub fn change(&mut self, uri: &Url, version: i32, text: &str) {
        self.notify(
            "textDocument/didChange",
            json!({"textDocument": {"uri": uri, "version": version}, "contentChanges": [{"text": text}]}),
        );
    }
}
