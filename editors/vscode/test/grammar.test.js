'use strict';
// The TextMate grammar (syntaxes/rsub.tmLanguage.json) tokenizes the example models and a
// version 2 sample with the scopes a theme needs. Run with `node --test test/`.
const { test, before } = require('node:test');
const assert = require('node:assert/strict');
const fs = require('node:fs');
const path = require('node:path');
const vsctm = require('vscode-textmate');
const oniguruma = require('vscode-oniguruma');

const EXT = path.resolve(__dirname, '..');
const REPO = path.resolve(EXT, '..', '..');
const GRAMMAR_PATH = path.join(EXT, 'syntaxes', 'rsub.tmLanguage.json');

let onigLib;
function loadOniguruma() {
  if (!onigLib) {
    const wasm = fs.readFileSync(require.resolve('vscode-oniguruma/release/onig.wasm'));
    onigLib = oniguruma.loadWASM({ data: wasm }).then(() => ({
      createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }));
  }
  return onigLib;
}

async function loadGrammar() {
  const registry = new vsctm.Registry({
    onigLib: loadOniguruma(),
    loadGrammar: async (scopeName) =>
      scopeName === 'source.rsub'
        ? vsctm.parseRawGrammar(fs.readFileSync(GRAMMAR_PATH, 'utf8'), GRAMMAR_PATH)
        : null,
  });
  const grammar = await registry.loadGrammar('source.rsub');
  if (!grammar) throw new Error(`could not load ${GRAMMAR_PATH}`);
  return grammar;
}

// [[{text, scopes}, ...], ...]: one array of tokens per line (LF or CRLF line ends).
function tokenize(grammar, text) {
  let stack = vsctm.INITIAL;
  return text.replace(/^\uFEFF/, '').split(/\r?\n/).map((line) => {
    const result = grammar.tokenizeLine(line, stack);
    stack = result.ruleStack;
    return result.tokens.map((t) => ({
      text: line.slice(t.startIndex, t.endIndex),
      scopes: t.scopes,
    }));
  });
}


const EXAMPLES = path.join(REPO, 'examples');
const V2 = path.join(EXT, 'test', 'fixtures', 'v2.rsub');
const V1_NAMES = path.join(EXT, 'test', 'fixtures', 'v1-names.rsub');

// The contract's words (rsub-language.md): section 2's keywords, section 3's functions and
// option words, section 7's new (contextual) keywords.
const V1_KEYWORDS = `units param let profile closed default tension sharp circle center radius points
  solid surface revolve segments levels poles ends limit export pi`.split(/\s+/);
const V2_KEYWORDS = `arc from to round through svg path scale move rotate mirror around shell rim
  flat angle tolerance range step group`.split(/\s+/);
const FUNCTIONS = `sin cos tan asin acos atan atan2 sqrt abs min max floor ceil round exp log
  arc_tension`.split(/\s+/);
const OPTION_WORDS = 'pi interpolate extend on off flat round'.split(' ');

let grammar;
const files = {};
before(async () => {
  grammar = await loadGrammar();
  const paths = fs.readdirSync(EXAMPLES).filter((f) => f.endsWith('.rsub')).map((f) => path.join(EXAMPLES, f));
  for (const p of [...paths.sort(), V2, V1_NAMES]) files[p] = tokenize(grammar, fs.readFileSync(p, 'utf8'));
});

const isMeta = (s) => s === 'source.rsub' || s.startsWith('meta.');
const where = (file, i) => `${path.relative(REPO, file)}:${i + 1}`;

// The token with exactly this text, the nth one (from 0) on the first line that contains `line`.
function token(lines, line, text, nth = 0) {
  const i = lines.findIndex((toks) => toks.map((t) => t.text).join('').includes(line));
  assert.notEqual(i, -1, `no line contains ${JSON.stringify(line)}`);
  const found = lines[i].filter((t) => t.text === text);
  assert.ok(found.length > nth, `line ${i + 1} has no token ${JSON.stringify(text)} #${nth}: ` +
    JSON.stringify(lines[i].map((t) => t.text)));
  return found[nth];
}

function assertScope(lines, line, text, scope, nth = 0) {
  const t = token(lines, line, text, nth);
  assert.ok(t.scopes.includes(scope),
    `${JSON.stringify(text)} in ${JSON.stringify(line)}: expected ${scope}, got ${t.scopes.join(' ')}`);
}

function regexSources(node, out = []) {
  if (Array.isArray(node)) node.forEach((n) => regexSources(n, out));
  else if (node && typeof node === 'object') {
    for (const [k, v] of Object.entries(node)) {
      if (['match', 'begin', 'end', 'while'].includes(k) && typeof v === 'string') out.push(v);
      else regexSources(v, out);
    }
  }
  return out;
}

test('every regex of the grammar compiles in Oniguruma (the engine VS Code uses)', async () => {
  await loadOniguruma();
  const sources = regexSources(JSON.parse(fs.readFileSync(GRAMMAR_PATH, 'utf8')));
  assert.ok(sources.length > 30);
  for (const src of sources) {
    assert.doesNotThrow(() => new oniguruma.OnigScanner([src]).dispose(), `does not compile: ${src}`);
  }
});

test('the example models and the samples are all there', () => {
  const examples = Object.keys(files).filter((f) => f.startsWith(EXAMPLES));
  assert.ok(examples.length >= 10, `only ${examples.length} examples in ${EXAMPLES}`);
});

test('no non-space text is left without a scope, and nothing is marked invalid', () => {
  for (const [file, lines] of Object.entries(files)) {
    lines.forEach((toks, i) => {
      for (const t of toks) {
        if (!/\S/.test(t.text)) continue;
        const scopes = t.scopes.filter((s) => !isMeta(s));
        assert.ok(scopes.length > 0, `${where(file, i)}: ${JSON.stringify(t.text)} has no scope (${t.scopes.join(' ')})`);
        assert.ok(!scopes.some((s) => s.startsWith('invalid.')), `${where(file, i)}: ${JSON.stringify(t.text)} is ${scopes}`);
      }
    });
  }
});

test('every comment of the examples is one comment token to the end of its line', () => {
  for (const [file, lines] of Object.entries(files)) {
    const text = fs.readFileSync(file, 'utf8').split(/\r?\n/);
    lines.forEach((toks, i) => {
      const hash = text[i].indexOf('#');
      if (hash === -1 || text[i].slice(0, hash).includes('"')) return;
      let at = 0;
      for (const t of toks) {
        if (at >= hash) assert.ok(t.scopes.includes('comment.line.number-sign.rsub'), `${where(file, i)}: ${JSON.stringify(t.text)}`);
        at += t.text.length;
      }
    });
  }
});

test('statement keywords, definitions and references', () => {
  const vase = files[path.join(EXAMPLES, 'vase.rsub')];
  assertScope(vase, 'units mm', 'units', 'keyword.other.statement.rsub');
  assertScope(vase, 'units mm', 'mm', 'constant.language.unit.rsub');
  assertScope(vase, 'param r = 20', 'param', 'keyword.other.statement.rsub');
  assertScope(vase, 'param r = 20', 'r', 'entity.name.variable.param.rsub');
  assertScope(vase, 'param h = 2.5 * r', 'r', 'variable.other.rsub');
  assertScope(vase, 'let foot', 'foot', 'entity.name.variable.let.rsub');
  assertScope(vase, 'profile body', 'body', 'entity.name.type.profile.rsub');
  assertScope(vase, 'solid vase', 'vase', 'entity.name.function.shape.rsub');
  assertScope(vase, 'solid vase', 'revolve', 'keyword.other.revolve.rsub');
  assertScope(vase, 'solid vase', 'body', 'variable.other.profile.rsub');
  assertScope(vase, 'solid vase', 'segments', 'keyword.other.option.rsub');
  assertScope(vase, '(foot, 0) sharp', 'sharp', 'keyword.other.profile.rsub');
  assertScope(vase, '(1.3*r, 0.3*h) tension 4', 'tension', 'keyword.other.profile.rsub');
  assertScope(vase, 'export vase "vase.stl"', 'vase.stl', 'string.quoted.double.rsub');
  const v2 = files[V2];
  assertScope(v2, 'surface sheet', 'sheet', 'entity.name.function.shape.rsub');
  assertScope(v2, 'group "Size"', 'group', 'keyword.other.statement.rsub');
  assertScope(v2, 'group "Size"', 'Size', 'string.quoted.double.rsub');
  assertScope(v2, 'profile ring closed', 'closed', 'keyword.other.profile.rsub');
});

test('numbers, comments, strings and escapes', () => {
  const v2 = files[V2];
  for (const n of ['12', '1e-3', '.5', '2.5E+2', '1.5']) assertScope(v2, 'let k =', n, 'constant.numeric.rsub');
  assertScope(v2, 'let k =', '*', 'keyword.operator.arithmetic.rsub');
  assertScope(v2, 'let k =', '=', 'keyword.operator.assignment.rsub');
  assertScope(v2, '# a fillet at the foot', '#', 'punctuation.definition.comment.rsub');
  assertScope(v2, '# a fillet at the foot', ' a fillet at the foot', 'comment.line.number-sign.rsub');
  assertScope(v2, 'base to rim', '\\"', 'constant.character.escape.rsub');
  assertScope(v2, 'base to rim', '\\"', 'string.quoted.double.rsub', 1);
  assertScope(v2, 'cups\\\\cup.stl', '\\\\', 'constant.character.escape.rsub');
  assertScope(v2, 'cups\\\\cup.stl', '"', 'punctuation.definition.string.end.rsub', 1);
  // a string ends at its line's end even if unterminated, so the next line is not a string
  const broken = tokenize(grammar, 'export a "oops\nparam b = 1');
  assertScope(broken, 'param b', 'param', 'keyword.other.statement.rsub');
});

test('function names are support.function only when a parenthesis follows', () => {
  const v2 = files[V2];
  assertScope(v2, 'let k =', 'arc_tension', 'support.function.rsub');
  assertScope(v2, 'r * cos(angle)', 'cos', 'support.function.rsub');
  assertScope(v2, 'tension round(1.5)', 'round', 'support.function.rsub');
  assertScope(v2, '(r, 0) round 3', 'round', 'keyword.other.profile.rsub');
  assertScope(v2, 'rim round', 'round', 'constant.language.option.rsub');
  const lines = tokenize(grammar, 'let a = sin (30) + atan2(1, 2) + sinus(1)\nlet b = 2 * pi + max\n(1, 2)');
  assertScope(lines, 'let a', 'sin', 'support.function.rsub');
  assertScope(lines, 'let a', 'atan2', 'support.function.rsub');
  assertScope(lines, 'let a', 'sinus', 'variable.other.rsub');
  assertScope(lines, 'let b', 'pi', 'constant.language.pi.rsub');
  assertScope(lines, 'let b', 'max', 'variable.other.rsub'); // its parenthesis is on the next line
});

test('version 2 words are keywords where the grammar expects them and names elsewhere', () => {
  const v2 = files[V2];
  // `angle`: a name after param, in expressions and as the value of an option; a keyword as an option
  assertScope(v2, 'param angle = 30', 'angle', 'entity.name.variable.param.rsub');
  assertScope(v2, 'let half = angle / 2', 'angle', 'variable.other.rsub');
  assertScope(v2, 'r * cos(angle)', 'angle', 'variable.other.rsub');
  assertScope(v2, 'revolve p angle 90', 'angle', 'keyword.other.option.rsub');
  assertScope(v2, 'revolve p angle angle', 'angle', 'keyword.other.option.rsub', 0);
  assertScope(v2, 'revolve p angle angle', 'angle', 'variable.other.rsub', 1);
  assertScope(v2, '    angle 270', 'angle', 'keyword.other.option.rsub');
  // `range LO to HI step S` after a param's expression, also on continuation lines
  assertScope(v2, 'param r = 20 range', 'range', 'keyword.other.param.rsub');
  assertScope(v2, 'param r = 20 range', 'to', 'keyword.other.param.rsub');
  assertScope(v2, 'param r = 20 range', 'step', 'keyword.other.param.rsub');
  assertScope(v2, 'param step = 2', 'step', 'entity.name.variable.param.rsub', 0);
  assertScope(v2, 'param step = 2', 'step', 'keyword.other.param.rsub', 1);
  assertScope(v2, 'a description on the next line', 'a description on the next line', 'meta.statement.param.rsub');
  assertScope(v2, 'param count', 'step', 'variable.other.rsub', 0);
  assertScope(v2, 'param count', 'step', 'variable.other.rsub', 1);
  assertScope(v2, 'param count', 'step', 'keyword.other.param.rsub', 2);
  assertScope(v2, 'param count', 'step', 'variable.other.rsub', 3);
  assertScope(v2, '    range 1 to 5', 'range', 'keyword.other.param.rsub');
  assertScope(v2, '    step 0.1', 'step', 'keyword.other.param.rsub');
  // profile items
  for (const w of ['arc', 'center', 'radius', 'from', 'to', 'points']) assertScope(v2, 'arc center (r, h / 2)', w, 'keyword.other.profile.rsub');
  assertScope(v2, 'through {', 'through', 'keyword.other.profile.rsub');
  assertScope(v2, '(0.8 * r, 0.8 * h) tension 2', 'tension', 'meta.item.through.rsub');
  for (const w of ['svg', 'path', 'scale', 'move', 'tolerance']) assertScope(v2, 'svg "grip.svg"', w, 'keyword.other.profile.rsub');
  assertScope(v2, 'svg "grip.svg"', 'grip.svg', 'string.quoted.double.rsub');
  // a point after an arc is not part of the arc
  assertScope(v2, '(r * cos(angle), h) sharp', 'sharp', 'meta.block.profile.rsub');
  assert.ok(!token(v2, '(r * cos(angle), h) sharp', 'sharp').scopes.includes('meta.item.arc.rsub'));
  // revolve options and placements
  assertScope(v2, 'solid cup', 'shell', 'keyword.other.option.rsub');
  assertScope(v2, 'solid cup', 'wall', 'variable.other.rsub');
  assertScope(v2, 'solid cup', 'rim', 'keyword.other.option.rsub');
  assertScope(v2, 'solid cup', 'tolerance', 'keyword.other.option.rsub');
  assertScope(v2, 'rim flat ends extend', 'flat', 'constant.language.option.rsub');
  assertScope(v2, 'rim flat ends extend', 'extend', 'constant.language.option.rsub');
  assertScope(v2, 'rim flat ends extend', 'off', 'constant.language.option.rsub');
  assertScope(v2, 'poles interpolate', 'interpolate', 'constant.language.option.rsub');
  assertScope(v2, 'angle angle poles pi', 'pi', 'constant.language.option.rsub');
  assertScope(v2, 'solid mug', 'rotate', 'keyword.other.placement.rsub');
  assertScope(v2, 'solid mug', 'move', 'keyword.other.placement.rsub');
  assertScope(v2, 'solid mug', '+', 'keyword.operator.arithmetic.rsub');
  assertScope(v2, 'solid knob', 'move', 'keyword.other.placement.rsub', 0); // inside the parentheses
  assertScope(v2, 'solid knob', 'around', 'keyword.other.placement.rsub');
  assertScope(v2, 'solid knob', 'shaft', 'variable.other.rsub');
  assertScope(v2, 'solid part', '&', 'keyword.operator.intersection.rsub');
  assertScope(v2, 'solid part', 'mirror', 'keyword.other.placement.rsub');
  assertScope(v2, 'solid part', 'scale', 'keyword.other.placement.rsub', 1);
  assertScope(v2, 'export (mug, knob)', 'knob', 'variable.other.rsub');
  assertScope(v2, 'export (mug, knob)', 'set.3mf', 'string.quoted.double.rsub');
});

test('a version 1 model that uses version 2 words as names gets no keyword for them', () => {
  const lines = files[V1_NAMES];
  let seen = 0;
  lines.forEach((toks, i) => {
    for (const t of toks) {
      if (!V2_KEYWORDS.includes(t.text) || t.scopes.some((s) => s.startsWith('comment.'))) continue;
      seen += 1;
      assert.ok(t.scopes.some((s) => s.startsWith('variable.') || s.startsWith('entity.name.')),
        `${where(V1_NAMES, i)}: ${t.text} is ${t.scopes.join(' ')}`);
    }
  });
  assert.ok(seen >= 30, `only ${seen} uses of version 2 words`);
});

test("every keyword of the contract is in the grammar and highlighted in the samples", () => {
  // The v1 words must match the repository's one grammar source (grammar/revsub.lark).
  const lark = fs.readFileSync(path.join(REPO, 'grammar', 'revsub.lark'), 'utf8').replace(/\/\/.*$/gm, '');
  const literals = new Set([...lark.matchAll(/"([a-z_]+)"/g)].map((m) => m[1]));
  const funcs = lark.match(/FUNC[^:]*:\s*\/\(([^)]*)\)/)[1].split('|');
  // version-2 words enter the grammar as they are built (contextual keywords)
  assert.deepEqual([...literals].filter((w) => !V1_KEYWORDS.includes(w) && !V2_KEYWORDS.includes(w)), [], 'a lark keyword missing from this test');
  assert.deepEqual(V1_KEYWORDS.filter((w) => !literals.has(w)), [], 'a contract keyword missing from revsub.lark');
  assert.deepEqual([...funcs].sort(), [...FUNCTIONS].sort());

  const sources = regexSources(JSON.parse(fs.readFileSync(GRAMMAR_PATH, 'utf8')));
  const tokens = Object.values(files).flat(2);
  const scoped = (word, ok) => tokens.some((t) => t.text === word && t.scopes.some(ok));
  for (const word of [...V1_KEYWORDS, ...V2_KEYWORDS, ...FUNCTIONS, ...OPTION_WORDS]) {
    const inRegex = new RegExp(`(^|[^A-Za-z0-9_])${word}([^A-Za-z0-9_]|$)`);
    assert.ok(sources.some((s) => inRegex.test(s)), `${word} is in no regex of the grammar`);
  }
  for (const word of [...V1_KEYWORDS, ...V2_KEYWORDS]) {
    assert.ok(scoped(word, (s) => s.startsWith('keyword.') || s.startsWith('constant.language.')),
      `${word} is never highlighted as a keyword in the samples`);
  }
  for (const word of FUNCTIONS) {
    const lines = tokenize(grammar, `let x = ${word}(1)`);
    assertScope(lines, 'let x', word, 'support.function.rsub');
  }
  for (const word of OPTION_WORDS) {
    assert.ok(scoped(word, (s) => s.startsWith('constant.language.')), `${word} is never an option value in the samples`);
  }
});
