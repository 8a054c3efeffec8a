// The client side of the extension: start `cellc lsp` for .cell files (the server does the
// rest: diagnostics, hover, definition, references, symbols, completion, formatting).
const vscode = require("vscode");
const { LanguageClient } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("cellarray").get("server.path", "cellc");
  const server = { command, args: ["lsp"] };
  client = new LanguageClient(
    "cellc",
    "cellc language server",
    { run: server, debug: server },
    { documentSelector: [{ scheme: "file", language: "cell" }] }
  );
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
