'use strict';
// package.json, language-configuration.json and the lock file agree with each other and with
// the contract: language id rsub for *.rsub, `#` comments, the grammar's scope, exact pins.
const { test } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');

const EXT = path.resolve(__dirname, '..');
const read = (p) => JSON.parse(fs.readFileSync(path.join(EXT, p), 'utf8'));
const pkg = read('package.json');

test('the manifest contributes the rsub language, its configuration and its grammar', () => {
  assert.equal(pkg.name, 'revsub');
  assert.ok(pkg.activationEvents.includes('onLanguage:rsub'));
  assert.ok(fs.existsSync(path.join(EXT, pkg.main)));
  const [lang] = pkg.contributes.languages;
  assert.equal(lang.id, 'rsub');
  assert.deepEqual(lang.extensions, ['.rsub']);
  const [grammar] = pkg.contributes.grammars;
  assert.equal(grammar.language, 'rsub');
  assert.equal(read(grammar.path).scopeName, grammar.scopeName);
  assert.equal(grammar.scopeName, 'source.rsub');
  const setting = pkg.contributes.configuration.properties['revsub.server.path'];
  assert.equal(setting.type, 'string');
  assert.equal(setting.default, 'revsub');

  const config = read(lang.configuration);
  assert.equal(config.comments.lineComment, '#');
  assert.deepEqual(config.brackets, [['{', '}'], ['(', ')']]);
  const pairs = config.autoClosingPairs.map((p) => p.open + p.close);
  for (const pair of ['{}', '()', '""']) assert.ok(pairs.includes(pair), `no auto-closing ${pair}`);
  const word = new RegExp(`^(?:${config.wordPattern})$`);
  for (const w of ['arc_tension', 'r2', '1.5', '.5', '2.5E+2']) assert.match(w, word);
});

test('every dependency is pinned to an exact version, and the lock file has those versions', () => {
  const lock = read('package-lock.json');
  const deps = { ...pkg.dependencies, ...pkg.devDependencies };
  for (const name of ['vscode-languageclient', 'vscode-textmate', 'vscode-oniguruma', '@vscode/vsce']) {
    assert.ok(deps[name], `${name} is not a dependency`);
  }
  assert.ok(pkg.dependencies['vscode-languageclient'], 'the client library must be a runtime dependency');
  for (const [name, version] of Object.entries(deps)) {
    assert.match(version, /^\d+\.\d+\.\d+$/, `${name} is not pinned: ${version}`);
    assert.equal(lock.packages[`node_modules/${name}`].version, version, `${name} in package-lock.json`);
  }
  assert.deepEqual(lock.packages[''].dependencies, pkg.dependencies);
  assert.deepEqual(lock.packages[''].devDependencies, pkg.devDependencies);
});
