'use strict';
// extension.js with stand-ins for the `vscode` API and vscode-languageclient: activation starts
// `<revsub.server.path> lsp` over stdio for rsub documents, a new path restarts the server, a
// server that fails to start is reported, and deactivation stops it.
const { test, beforeEach } = require('node:test');
const assert = require('node:assert/strict');
const Module = require('node:module');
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
  settings['server.path'] = '/opt/venv/bin/revsub';
  await ext.activate({ subscriptions: [] });
  assert.equal(clients[0].serverOptions.command, '/opt/venv/bin/revsub');
  assert.deepEqual(clients[0].serverOptions.args, ['lsp']);
  assert.equal(ext.serverOptions({ get: () => '  ' }).command, 'revsub');
  assert.equal(ext.serverOptions({ get: () => undefined }).command, 'revsub');
  await ext.deactivate();
});

test('changing revsub.server.path restarts the server with the new path; other settings do not', async () => {
  const ext = loadExtension();
  await ext.activate({ subscriptions: [] });
  assert.equal(configListeners.length, 1);
  await configListeners[0](change('editor.fontSize'));
  assert.equal(clients.length, 1);
  settings['server.path'] = '/usr/local/bin/revsub';
  await configListeners[0](change('revsub.server.path'));
  assert.equal(clients.length, 2);
  assert.equal(clients[0].state, 'stopped');
  assert.equal(clients[1].state, 'running');
  assert.equal(clients[1].serverOptions.command, '/usr/local/bin/revsub');
  await ext.deactivate();
  assert.equal(clients[1].state, 'stopped');
});

test('a server that cannot start is reported with the command and the setting to fix', async () => {
  const ext = loadExtension();
  failStart = true;
  settings['server.path'] = 'no-such-revsub';
  await ext.activate({ subscriptions: [] });
  assert.equal(errors.length, 1);
  assert.match(errors[0], /no-such-revsub lsp/);
  assert.match(errors[0], /revsub\.server\.path/);
  await ext.deactivate(); // nothing to stop; must not throw
});
