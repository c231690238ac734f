// Starts `hybridlang lsp` (pip install 'hybridlang[lsp]') for .ha files.
const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const command = vscode.workspace.getConfiguration("hybridlang").get("server.command", ["hybridlang", "lsp"]);
  const server = { command: command[0], args: command.slice(1), transport: TransportKind.stdio };
  client = new LanguageClient(
    "hybridlang",
    "hybridlang",
    { run: server, debug: server },
    { documentSelector: [{ scheme: "file", language: "hybridlang" }] }
  );
  context.subscriptions.push(client);
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
