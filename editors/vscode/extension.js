'use strict';
// The revsub extension's client: it starts the revsub language server (`revsub lsp`, LSP over
// stdio) for .rsub files. The highlighting comes from syntaxes/rsub.tmLanguage.json alone, so it
// works without the server.
const fs = require('node:fs');
const path = require('node:path');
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

// The executable a command names (a path, or a name looked up on PATH), or undefined.
function findExecutable(command, env = process.env) {
  const windows = process.platform === 'win32';
  const suffixes = windows ? ['', ...(env.PATHEXT || '.EXE;.CMD;.BAT').split(';')] : [''];
  const dirs = command.includes('/') || (windows && command.includes('\\'))
    ? ['']
    : (env.PATH || '').split(path.delimiter).filter(Boolean);
  for (const dir of dirs) {
    for (const suffix of suffixes) {
      const file = path.resolve(dir, command + suffix);
      try {
        if (fs.statSync(file).isFile()) {
          fs.accessSync(file, fs.constants.X_OK);
          return file;
        }
      } catch {
        // not this one
      }
    }
  }
  return undefined;
}

async function start() {
  const options = serverOptions(vscode.workspace.getConfiguration(SECTION));
  if (!findExecutable(options.command)) {
    vscode.window.showErrorMessage(
      `revsub: cannot start the language server: \`${options.command}\` was not found. ` +
        'Install revsub or set "revsub.server.path" to the revsub executable. Highlighting works without it.'
    );
    return;
  }
  client = new LanguageClient(SECTION, 'revsub language server', options, clientOptions());
  try {
    await client.start();
  } catch {
    // vscode-languageclient has shown the error and logged it in the Output panel
    client = undefined;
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

module.exports = { activate, deactivate, serverOptions, clientOptions, findExecutable };
