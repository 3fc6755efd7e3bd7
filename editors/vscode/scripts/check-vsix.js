'use strict';
// Checks a built .vsix (default ../../out/<name>-<version>.vsix): it holds the manifest, the
// client, the grammar, the language configuration and every runtime dependency of the lock file,
// none of the development ones, and its extension.js loads from the unpacked archive alone
// (with a stand-in for the `vscode` module), resolving vscode-languageclient inside it.
// Needs `unzip` on PATH. Usage: node scripts/check-vsix.js [FILE.vsix]
const assert = require('node:assert/strict');
const { execFileSync } = require('node:child_process');
const fs = require('node:fs');
const Module = require('node:module');
const os = require('node:os');
const path = require('node:path');

const EXT = path.resolve(__dirname, '..');
const pkg = require(path.join(EXT, 'package.json'));
const lock = require(path.join(EXT, 'package-lock.json'));
const vsix = path.resolve(process.argv[2] || path.join(EXT, '..', '..', 'out', `${pkg.name}-${pkg.version}.vsix`));

const files = new Set(execFileSync('unzip', ['-Z1', vsix], { encoding: 'utf8' }).split('\n').filter(Boolean));
for (const f of ['package.json', 'extension.js', 'language-configuration.json', 'syntaxes/rsub.tmLanguage.json']) {
  assert.ok(files.has(`extension/${f}`), `${f} is not in ${vsix}`);
}
const modules = Object.entries(lock.packages).filter(([p]) => p.startsWith('node_modules/'));
const runtime = modules.filter(([, info]) => !info.dev).map(([p]) => p);
const dev = modules.filter(([, info]) => info.dev).map(([p]) => p);
assert.ok(runtime.includes('node_modules/vscode-languageclient'));
for (const p of runtime) assert.ok(files.has(`extension/${p}/package.json`), `runtime dependency ${p} is missing`);
for (const p of dev) assert.ok(!files.has(`extension/${p}/package.json`), `development dependency ${p} is packaged`);
assert.ok(![...files].some((f) => f.startsWith('extension/test/')), 'the tests are packaged');

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'revsub-vsix-'));
try {
  execFileSync('unzip', ['-q', vsix, '-d', dir]);
  const load = Module._load;
  // every member of the stand-in is a function that also works as a base class
  const stub = new Proxy({}, { get: () => function Stub() { return { dispose() {} }; } });
  Module._load = function (request, ...rest) {
    return request === 'vscode' ? stub : load.call(this, request, ...rest);
  };
  try {
    const ext = require(path.join(dir, 'extension', 'extension.js'));
    assert.equal(typeof ext.activate, 'function');
    assert.equal(typeof ext.deactivate, 'function');
    assert.deepEqual(ext.serverOptions({ get: () => undefined }).args, ['lsp']);
  } finally {
    Module._load = load;
  }
  const client = Object.keys(require.cache).find((f) => f.includes(`${path.sep}vscode-languageclient${path.sep}`));
  assert.ok(client && client.startsWith(dir), `vscode-languageclient was not loaded from the .vsix (${client})`);
} finally {
  fs.rmSync(dir, { recursive: true, force: true });
}
console.log(`${path.relative(process.cwd(), vsix)}: ${files.size} files, ${runtime.length} runtime dependencies, loads on its own`);
