'use strict';
// The revsub extension's client: it starts the revsub language server (`revsub lsp`, LSP over
// stdio) for .rsub files. The highlighting comes from syntaxes/rsub.tmLanguage.json alone, so it
// works without the server; a server that cannot start is reported once and not retried.
const vscode = require('vscode');
const { LanguageClient, TransportKind } = require('vscode-languageclient/node');

const SECTION = 'revsub';
let client;

// The command that starts the server: the `revsub.server.path` setting (default `revsub`,
// looked up on PATH) with the argument `lsp`.
function serverOptions(config) {
  const command = (config.get('server.path') || '').trim() || 'revsub';
  return { command, args: ['lsp'], transport: TransportKind.stdio };
}

function clientOptions() {
  return {
    documentSelector: [
      { scheme: 'file', language: 'rsub' },
      { scheme: 'untitled', language: 'rsub' },
    ],
    synchronize: { configurationSection: SECTION },
  };
}

async function start() {
  const options = serverOptions(vscode.workspace.getConfiguration(SECTION));
  client = new LanguageClient(SECTION, 'revsub language server', options, clientOptions());
  try {
    await client.start();
  } catch (err) {
    client = undefined;
    vscode.window.showErrorMessage(
      `revsub: could not start the language server \`${options.command} lsp\` (${err && err.message ? err.message : err}). ` +
        'Install revsub or set "revsub.server.path" to the revsub executable.'
    );
  }
}

async function stop() {
  const running = client;
  client = undefined;
  if (running) await running.stop();
}

async function activate(context) {
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (event.affectsConfiguration(`${SECTION}.server.path`)) {
        await stop();
        await start();
      }
    })
  );
  await start();
}

function deactivate() {
  return stop();
}

module.exports = { activate, deactivate, serverOptions, clientOptions };
