// The page's logic that needs no browser (revsub/view/static/payload.js), run by
// tests/test_view.py with `node --test`.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  formatNumber, meshViews, paramControl, sameControls, snapToStep, tidy,
} from '../../revsub/view/static/payload.js';

function block() {
  // two triangles on four vertices, normals, and one cage segment, laid out as payload.py does
  const pos = new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]);
  const nor = new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1]);
  const idx = new Uint32Array([0, 1, 2, 0, 2, 3]);
  const cage = new Float32Array([0, 0, 0, 1, 1, 1]);
  const parts = [pos, nor, idx, cage];
  const size = parts.reduce((n, p) => n + p.byteLength, 0);
  const buf = new ArrayBuffer(size);
  let off = 0;
  const arrays = {};
  ['positions', 'normals', 'indices', 'cage'].forEach((k, i) => {
    new Uint8Array(buf, off, parts[i].byteLength).set(new Uint8Array(parts[i].buffer));
    arrays[k] = { offset: off, count: parts[i].length };
    off += parts[i].byteLength;
  });
  return { buf, shape: { name: 's', vertices: 4, triangles: 2, arrays } };
}

test('meshViews wraps the arrays without copying', () => {
  const { buf, shape } = block();
  const v = meshViews(buf, shape);
  assert.deepEqual([...v.indices], [0, 1, 2, 0, 2, 3]);
  assert.equal(v.positions.buffer, buf);
  assert.deepEqual([...v.positions.slice(3, 6)], [1, 0, 0]);
  assert.deepEqual([...v.cage], [0, 0, 0, 1, 1, 1]);
  assert.equal(v.normals.length, 12);
});

test('meshViews refuses a block that does not match its description', () => {
  const { buf, shape } = block();
  assert.throws(() => meshViews(buf.slice(0, 40), shape), /past the end/);
  const wrong = structuredClone(shape);
  wrong.vertices = 5;
  assert.throws(() => meshViews(buf, wrong), /expected 5/);
  const bad = structuredClone(shape);
  bad.arrays.indices.offset += 2;
  assert.throws(() => meshViews(buf, bad), /misaligned/);
  // a triangle that names a vertex beyond the positions
  const { buf: b2, shape: s2 } = block();
  new Uint32Array(b2, s2.arrays.indices.offset, 6)[5] = 9;
  assert.throws(() => meshViews(b2, s2), /names vertex 9 of 4/);
  const none = structuredClone(shape);
  delete none.arrays.positions;
  assert.throws(() => meshViews(buf, none), /no positions/);
});

test('a param with a range is a slider, one without is a number box', () => {
  const s = paramControl({ name: 'r', value: 20, min: 10, max: 40, step: 0.5, description: 'radius' });
  assert.equal(s.kind, 'slider');
  assert.equal(s.step, 0.5);
  assert.equal(s.description, 'radius');
  const n = paramControl({ name: 'h', value: 50 });
  assert.equal(n.kind, 'number');
  assert.equal(n.step, 'any');
  assert.equal(paramControl({ name: 'q', value: 1, min: 3, max: 3 }).kind, 'number');
  // without a step: a hundredth of the range, and any value inside is accepted
  const free = paramControl({ name: 'f', value: 0, min: 0, max: 3 });
  assert.equal(free.step, 0.03);
  assert.equal(snapToStep(1.234, free), 1.234);
});

test('slider values stay in the range and on the step grid from min', () => {
  const c = paramControl({ name: 'a', value: 0.3, min: 0.1, max: 1, step: 0.2 });
  assert.equal(snapToStep(0.29, c), 0.3);
  assert.equal(snapToStep(0.5, c), 0.5);
  assert.equal(snapToStep(5, c), 0.9); // 1.1 would be past max
  assert.equal(snapToStep(-5, c), 0.1);
  assert.equal(snapToStep('x', c), null);
  assert.equal(tidy(0.1 + 0.2), 0.3);
  const box = paramControl({ name: 'h', value: 50 });
  assert.equal(snapToStep('1e3', box), 1000);
});

test('numbers read as a user reads them', () => {
  assert.equal(formatNumber(20), '20');
  assert.equal(formatNumber(0.30000000000000004), '0.3');
  assert.equal(formatNumber(1234567.891), '1234570');
  assert.equal(formatNumber(12345678), '1.2346e+7');
  assert.equal(formatNumber(1e-6), '1.0000e-6');
});

test('controls are rebuilt only when names or ranges change', () => {
  const a = [{ name: 'r', value: 1, min: 0, max: 2 }];
  assert.ok(sameControls(a, [{ name: 'r', value: 1.5, min: 0, max: 2 }]));
  assert.ok(!sameControls(a, [{ name: 'r', value: 1, min: 0, max: 3 }]));
  assert.ok(!sameControls(a, [{ name: 's', value: 1, min: 0, max: 2 }]));
  assert.ok(!sameControls(null, a));
});
