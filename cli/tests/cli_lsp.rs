//! `cellc lsp` driven as a subprocess by a client speaking JSON-RPC over its pipes (not by
//! calling handler functions): open the arm, introduce an error and see its diagnostic at
//! the right range, fix it and see it cleared, then hover, definition, references, symbols,
//! completion and formatting; and bad input (garbage, bad JSON, an unknown method, a
//! document of 50 MB, an import that is not UTF-8) answered in the protocol's form while the
//! server keeps running.
#![allow(clippy::disallowed_methods)] // a test reads and writes its fixtures directly

#[path = "support/cellc_cli.rs"]
mod cellc_cli;

#[path = "support/lsp_client.rs"]
mod lsp_client;

use cellc_cli::{root, scratch};
use lsp_client::Client;
use lsp_types::Url;
use serde_json::{json, Value};

/// The line and UTF-16 column of byte `at` (the arm is ASCII where the test points).
fn pos(text: &str, at: usize) -> Value {
    let line = text[..at].matches('\n').count();
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1);
    json!({"line": line, "character": col})
}

fn errors(ds: &[Value]) -> Vec<&Value> {
    ds.iter().filter(|d| d["severity"] == 1).collect()
}

#[test]
fn a_client_edits_the_arm_and_asks_about_it() {
    let path = root()
        .join("examples/arm26.cell")
        .canonicalize()
        .expect("the arm");
    let uri = Url::from_file_path(&path).expect("a file URI");
    let arm = std::fs::read_to_string(&path).expect("the arm");
    let mut c = Client::start(env!("CARGO_BIN_EXE_cellc").as_ref(), &root());
    let init = c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    let caps = &init["result"]["capabilities"];
    for cap in [
        "hoverProvider",
        "definitionProvider",
        "referencesProvider",
        "documentSymbolProvider",
        "documentFormattingProvider",
    ] {
        assert_eq!(caps[cap], json!(true), "{cap}: {init}");
    }
    c.notify("initialized", json!({}));
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "cell", "version": 1, "text": arm}}),
    );
    let ds = c.diagnostics_for(&uri);
    assert!(errors(&ds).is_empty(), "{ds:?}");

    // an unknown name: its diagnostic at the name, with the code
    let broken = arm.replacen("coord psi = 76.4*pi/180;", "coord psi = 76.4*pii/180;", 1);
    let at = broken.find("pii").expect("the typo");
    c.change(&uri, 2, &broken);
    let ds = c.diagnostics_for(&uri);
    let errs = errors(&ds);
    assert_eq!(errs.len(), 1, "{ds:?}");
    let e = errs[0];
    assert_eq!(e["range"]["start"], pos(&broken, at), "{e}");
    assert_eq!(e["range"]["end"], pos(&broken, at + 3), "{e}");
    assert!(
        e["code"].as_str().is_some_and(|c| c.starts_with('E')),
        "{e}"
    );
    assert!(
        e["message"].as_str().is_some_and(|m| m.contains("pii")),
        "{e}"
    );
    // with errors, the parts that parse still have symbols and hover
    let hover = c.request("textDocument/hover", json!({"textDocument": {"uri": uri}, "position": pos(&broken, broken.find("link upper").unwrap() + 5)}));
    assert!(
        hover["result"]["contents"]["value"]
            .as_str()
            .is_some_and(|v| v.contains("link")),
        "{hover}"
    );

    c.change(&uri, 3, &arm);
    let ds = c.diagnostics_for(&uri);
    assert!(errors(&ds).is_empty(), "cleared: {ds:?}");

    // hover: a cell type with its params' values and where it is from
    let mef = arm.find("element MEF = MEF(").unwrap() + "element MEF = ".len();
    let h = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, mef)}),
    );
    let text = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(text.contains("`Fmax = 1420`"), "{text}");
    assert!(
        text.contains("inputs:") && text.contains("`lambda`"),
        "{text}"
    );
    // a param: its value and whether it is tunable
    let kp = arm.find("tunable param kp").unwrap() + "tunable param ".len();
    let h = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, kp)}),
    );
    let text = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(text.contains("tunable: yes"), "{text}");
    // a path: the element along it, its length and moment arms at the initial posture
    let mef_path = arm.find("path mef =").unwrap() + "path ".len();
    let h = c.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, mef_path)}),
    );
    let text = h["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_default()
        .to_string();
    assert!(text.contains("element `MEF`: length 0."), "{text}");
    assert!(
        text.contains("moment arms psi:") && text.contains("phi:"),
        "{text}"
    );

    // definition: `on upper` of a point goes to `link upper` of its system
    let sys = arm.find("system Arm26").expect("the arm system");
    let use_at = sys + arm[sys..].find("point mef_o on upper").unwrap() + "point mef_o on ".len();
    let link_at = sys + arm[sys..].find("link upper").unwrap() + "link ".len();
    let d = c.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, use_at)}),
    );
    assert_eq!(d["result"]["uri"], uri.as_str(), "{d}");
    assert_eq!(d["result"]["range"]["start"], pos(&arm, link_at), "{d}");
    // into the imported file
    let base = arm.find("Haeufle2014(").unwrap();
    let d = c.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, base)}),
    );
    assert!(
        d["result"]["uri"]
            .as_str()
            .is_some_and(|u| u.ends_with("lib/haeufle2014.cell")),
        "{d}"
    );

    // references: point `hand` of the first system, its definition and its uses
    let hand = arm.find("point hand").unwrap() + "point ".len();
    let r = c.request("textDocument/references", json!({"textDocument": {"uri": uri}, "position": pos(&arm, hand), "context": {"includeDeclaration": true}}));
    let refs = r["result"].as_array().cloned().unwrap_or_default();
    assert_eq!(refs.len(), 3, "the point and x(hand), z(hand): {r}");

    // symbols: the items, with their names inside
    let s = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    let syms = s["result"].as_array().cloned().unwrap_or_default();
    let names: Vec<&str> = syms.iter().filter_map(|s| s["name"].as_str()).collect();
    for n in ["ArmMechanics", "MEF", "Arm26", "lib/haeufle2014.cell"] {
        assert!(names.contains(&n), "{n} in {names:?}");
    }
    let arm26 = syms.iter().find(|s| s["name"] == "Arm26").unwrap();
    let kids: Vec<&str> = arm26["children"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|k| k["name"].as_str())
        .collect();
    assert!(
        kids.contains(&"psi") && kids.contains(&"mef") && kids.contains(&"upper"),
        "{kids:?}"
    );

    // completion: in an override list, the cell type's params
    let inside = arm.find("Haeufle2014(Fmax").unwrap() + "Haeufle2014(".len();
    let comp = c.request(
        "textDocument/completion",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, inside)}),
    );
    let labels: Vec<&str> = comp["result"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|i| i["label"].as_str())
        .collect();
    assert!(
        labels.contains(&"Fmax") && labels.contains(&"lCEopt"),
        "{labels:?}"
    );
    assert!(!labels.contains(&"cell"), "{labels:?}");
    let comp = c.request(
        "textDocument/completion",
        json!({"textDocument": {"uri": uri}, "position": pos(&arm, 0)}),
    );
    let labels: Vec<&str> = comp["result"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|i| i["label"].as_str())
        .collect();
    assert!(
        labels.contains(&"system") && labels.contains(&"Haeufle2014") && labels.contains(&"sqrt"),
        "{labels:?}"
    );

    // formatting: the whole file replaced by `cellc fmt`'s layout
    let f = c.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    let edits = f["result"].as_array().cloned().unwrap_or_default();
    assert_eq!(edits.len(), 1, "{f}");
    let want = cellc::syntax::format_source(0, &arm).expect("the arm formats");
    assert_eq!(edits[0]["newText"].as_str(), Some(want.as_str()));
    assert_eq!(
        edits[0]["range"]["start"],
        json!({"line": 0, "character": 0})
    );

    c.request("shutdown", Value::Null);
    c.notify("exit", Value::Null);
    let status = c.child.wait().expect("the server exits");
    assert!(status.success(), "{status:?}");
}

#[test]
fn bad_input_is_answered_in_the_protocol_and_the_server_keeps_running() {
    let mut c = Client::start(env!("CARGO_BIN_EXE_cellc").as_ref(), &root());
    c.request(
        "initialize",
        json!({"processId": null, "rootUri": null, "capabilities": {}}),
    );
    // garbage that is no header
    c.send_raw(b"hello there\r\n\r\n");
    let m = c.next();
    assert_eq!(m["id"], Value::Null, "{m}");
    assert_eq!(m["error"]["code"], -32700, "{m}");
    // a body that is not JSON, and one that is not UTF-8
    c.send_raw(b"Content-Length: 5\r\n\r\n{oops");
    assert_eq!(c.next()["error"]["code"], -32700);
    c.send_raw(b"Content-Length: 3\r\n\r\n\"\xff\"");
    assert_eq!(c.next()["error"]["code"], -32700);
    // JSON that is no message
    c.send_raw(b"Content-Length: 2\r\n\r\n[]");
    assert_eq!(c.next()["error"]["code"], -32600);
    // an unknown method
    let r = c.request("cellc/nothing", json!({}));
    assert_eq!(r["error"]["code"], -32601, "{r}");
    // bad params
    let r = c.request("textDocument/hover", json!({"nonsense": 1}));
    assert_eq!(r["error"]["code"], -32602, "{r}");

    // an import that is not UTF-8: a diagnostic on the import
    let d = scratch("lsp", "utf8");
    std::fs::write(d.join("bad.cell"), b"// caf\xe9\ncell B { force = 1; }\n").unwrap();
    let main = d.join("main.cell");
    let text = "import \"bad.cell\";\ncell S { param k = 1; force = k; }\n";
    std::fs::write(&main, text).unwrap();
    let uri = Url::from_file_path(&main).unwrap();
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri, "languageId": "cell", "version": 1, "text": text}}),
    );
    let ds = c.diagnostics_for(&uri);
    assert!(ds.iter().any(|d| d["code"] == "E0005"), "{ds:?}");

    // an error inside an imported file is published for that file
    std::fs::write(d.join("lib.cell"), "cell L {\n    force = ;\n}\n").unwrap();
    let user = d.join("user.cell");
    let text = "import \"lib.cell\";\ncell U { force = 1; }\n";
    std::fs::write(&user, text).unwrap();
    let user_uri = Url::from_file_path(&user).unwrap();
    let lib_uri = Url::from_file_path(d.join("lib.cell")).unwrap();
    c.notify("textDocument/didOpen", json!({"textDocument": {"uri": user_uri, "languageId": "cell", "version": 1, "text": text}}));
    let ds = c.diagnostics_for(&lib_uri);
    assert_eq!(errors(&ds).len(), 1, "{ds:?}");
    assert_eq!(ds[0]["range"]["start"]["line"], 1, "{:?}", ds[0]);

    // a 50 MB document: refused with a diagnostic, the server still answers
    let big = format!(
        "cell S {{ force = 1; }}\n{}",
        "// padding padding padding padding padding padding\n".repeat(1 << 20)
    );
    assert!(big.len() > 50_000_000);
    let big_uri = Url::from_file_path(d.join("big.cell")).unwrap();
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": big_uri, "languageId": "cell", "version": 1, "text": big}}),
    );
    let ds = c.diagnostics_for(&big_uri);
    assert_eq!(errors(&ds).len(), 1, "{ds:?}");
    assert!(
        ds[0]["message"].as_str().is_some_and(|m| m.contains("MiB")),
        "{:?}",
        ds[0]
    );
    let s = c.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    assert_eq!(s["result"][1]["name"], "S", "{s}");

    c.request("shutdown", Value::Null);
    c.notify("exit", Value::Null);
    assert!(c.child.wait().expect("exit").success());
    let _ = std::fs::remove_dir_all(&d);
}
