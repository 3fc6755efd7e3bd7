'use strict';
// extension.js with stand-ins for the `vscode` API and vscode-languageclient: activation starts
// `<revsub.server.path> lsp` over stdio for rsub documents, a new path restarts the server, a
// missing executable is reported instead of started, and deactivation stops the server.
const { test, before, after, beforeEach } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const Module = require('node:module');
const os = require('node:os');
const path = require('node:path');

const EXTENSION = path.resolve(__dirname, '..', 'extension.js');
const STDIO = 'stdio-transport';

let settings, clients, errors, configListeners, failStart;

const fakeVscode = {
  workspace: {
    getConfiguration: (section) => {
      assert.equal(section, 'revsub');
      return { get: (key) => settings[key] };
    },
    onDidChangeConfiguration: (listener) => {
      configListeners.push(listener);
      return { dispose() {} };
    },
  },
  window: { showErrorMessage: (message) => errors.push(message) },
};

class FakeClient {
  constructor(id, name, serverOptions, clientOptions) {
    Object.assign(this, { id, name, serverOptions, clientOptions, state: 'new' });
    clients.push(this);
  }
  async start() {
    if (failStart) throw new Error('spawn nope ENOENT');
    this.state = 'running';
  }
  async stop() {
    this.state = 'stopped';
  }
}

const fakeLanguageClient = { LanguageClient: FakeClient, TransportKind: { stdio: STDIO } };

function loadExtension() {
  const load = Module._load;
  Module._load = function (request, ...rest) {
    if (request === 'vscode') return fakeVscode;
    if (request === 'vscode-languageclient/node') return fakeLanguageClient;
    return load.call(this, request, ...rest);
  };
  try {
    delete require.cache[EXTENSION];
    return require(EXTENSION);
  } finally {
    Module._load = load;
  }
}

// a PATH with executables named revsub and other-revsub, and a non-executable file not-revsub
let bin, savedPath;
before(() => {
  bin = fs.mkdtempSync(path.join(os.tmpdir(), 'revsub-client-'));
  for (const [name, mode] of [['revsub', 0o755], ['other-revsub', 0o755], ['not-revsub', 0o644]]) {
    fs.writeFileSync(path.join(bin, name), '#!/bin/sh\n', { mode });
  }
  savedPath = process.env.PATH;
  process.env.PATH = bin;
});
after(() => {
  process.env.PATH = savedPath;
  fs.rmSync(bin, { recursive: true, force: true });
});

beforeEach(() => {
  settings = { 'server.path': 'revsub' };
  clients = [];
  errors = [];
  configListeners = [];
  failStart = false;
});

const change = (key) => ({ affectsConfiguration: (k) => k === key });

test('activation starts `revsub lsp` over stdio for rsub documents', async () => {
  const ext = loadExtension();
  const context = { subscriptions: [] };
  await ext.activate(context);
  assert.equal(clients.length, 1);
  const [c] = clients;
  assert.equal(c.state, 'running');
  assert.equal(c.id, 'revsub'); // so `revsub.trace.server` applies
  assert.deepEqual(c.serverOptions, { command: 'revsub', args: ['lsp'], transport: STDIO });
  assert.deepEqual(c.clientOptions.documentSelector.map((d) => d.language), ['rsub', 'rsub']);
  assert.ok(context.subscriptions.length >= 1);
  await ext.deactivate();
  assert.equal(c.state, 'stopped');
});

test('the revsub.server.path setting picks the executable; a blank one falls back to revsub', async () => {
  const ext = loadExtension();
  settings['server.path'] = path.join(bin, 'other-revsub');
  await ext.activate({ subscriptions: [] });
  assert.equal(clients[0].serverOptions.command, path.join(bin, 'other-revsub'));
  assert.deepEqual(clients[0].serverOptions.args, ['lsp']);
  assert.equal(ext.serverOptions({ get: () => '  ' }).command, 'revsub');
  assert.equal(ext.serverOptions({ get: () => undefined }).command, 'revsub');
  await ext.deactivate();
});

test('the executable is looked up on PATH, or taken as a path when it has a slash', () => {
  const { findExecutable } = loadExtension();
  assert.equal(findExecutable('revsub'), path.join(bin, 'revsub'));
  assert.equal(findExecutable(path.join(bin, 'revsub')), path.join(bin, 'revsub'));
  assert.equal(findExecutable('no-such-revsub'), undefined);
  assert.equal(findExecutable(path.join(bin, 'no-such-revsub')), undefined);
  if (process.platform !== 'win32') assert.equal(findExecutable('not-revsub'), undefined);
  assert.equal(findExecutable('revsub', { PATH: '' }), undefined);
});

test('changing revsub.server.path restarts the server with the new path; other settings do not', async () => {
  const ext = loadExtension();
  await ext.activate({ subscriptions: [] });
  assert.equal(configListeners.length, 1);
  await configListeners[0](change('editor.fontSize'));
  assert.equal(clients.length, 1);
  settings['server.path'] = 'other-revsub';
  await configListeners[0](change('revsub.server.path'));
  assert.equal(clients.length, 2);
  assert.equal(clients[0].state, 'stopped');
  assert.equal(clients[1].state, 'running');
  assert.equal(clients[1].serverOptions.command, 'other-revsub');
  await ext.deactivate();
  assert.equal(clients[1].state, 'stopped');
});

test('a missing executable is reported with the setting to fix, and no client is started', async () => {
  const ext = loadExtension();
  settings['server.path'] = 'no-such-revsub';
  await ext.activate({ subscriptions: [] });
  assert.equal(clients.length, 0);
  assert.equal(errors.length, 1);
  assert.match(errors[0], /`no-such-revsub` was not found/);
  assert.match(errors[0], /revsub\.server\.path/);
  // setting a good path later starts the server
  settings['server.path'] = 'revsub';
  await configListeners[0](change('revsub.server.path'));
  assert.equal(clients.length, 1);
  assert.equal(clients[0].state, 'running');
  await ext.deactivate();
});

test('a server that fails to start is left to the client library to report', async () => {
  const ext = loadExtension();
  failStart = true;
  await ext.activate({ subscriptions: [] });
  assert.equal(clients.length, 1);
  assert.equal(errors.length, 0); // vscode-languageclient shows its own error
  await ext.deactivate(); // nothing to stop; must not throw
  assert.equal(clients[0].state, 'new');
});
