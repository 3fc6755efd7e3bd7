// The page's logic that needs no browser (revsub/view/static/payload.js), run by
// tests/test_view.py with `node --test`.
import assert from 'node:assert/strict';
import { test } from 'node:test';
import {
  clusterCell, clusterMesh, formatNumber, meshArea, meshViews, paramControl, sameControls,
  snapToStep, tidy,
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

// a sphere of radius 1 as a latitude-longitude grid: rows x cols quads, poles as fans
function sphere(rows, cols) {
  const pos = [0, 0, -1];
  for (let i = 1; i < rows; i++) {
    const th = Math.PI * (i / rows - 0.5);
    for (let j = 0; j < cols; j++) {
      const ph = (2 * Math.PI * j) / cols;
      pos.push(Math.cos(th) * Math.cos(ph), Math.cos(th) * Math.sin(ph), Math.sin(th));
    }
  }
  pos.push(0, 0, 1);
  const top = pos.length / 3 - 1;
  const at = (i, j) => 1 + (i - 1) * cols + (j % cols);
  const idx = [];
  for (let j = 0; j < cols; j++) idx.push(0, at(1, j + 1), at(1, j));
  for (let i = 1; i < rows - 1; i++) {
    for (let j = 0; j < cols; j++) idx.push(at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i + 1, j));
  }
  for (let j = 0; j < cols; j++) idx.push(top, at(rows - 1, j), at(rows - 1, j + 1));
  const positions = new Float32Array(pos);
  return { positions, normals: new Float32Array(pos), indices: new Uint32Array(idx) };
}

test('meshArea of a fine sphere is near 4 pi', () => {
  const s = sphere(200, 400);
  const a = meshArea(s.positions, s.indices);
  assert.ok(Math.abs(a - 4 * Math.PI) < 1e-3 * 4 * Math.PI, String(a));
});

test('clusterMesh leaves about the target number of triangles, on the surface', () => {
  const s = sphere(400, 800); // 638,400 triangles
  const tris = s.indices.length / 3;
  const target = 40000;
  const cell = clusterCell(meshArea(s.positions, s.indices), target);
  const c = clusterMesh(s.positions, s.normals, s.indices, cell, tris / 2);
  assert.ok(c !== null);
  const n = c.positions.length / 3, f = c.indices.length / 3;
  assert.ok(f > target / 3 && f < 3 * target, `${f} triangles for ${target}`);
  let max = 0;
  for (const i of c.indices) max = Math.max(max, i);
  assert.ok(max < n);
  for (let i = 0; i < n; i++) {
    const r = Math.hypot(c.positions[3 * i], c.positions[3 * i + 1], c.positions[3 * i + 2]);
    // each coarse vertex is a mean of points of the sphere within one cube: near it, inside
    assert.ok(r <= 1 + 1e-6 && r > 1 - cell * cell, `radius ${r}`);
    const len = Math.hypot(c.normals[3 * i], c.normals[3 * i + 1], c.normals[3 * i + 2]);
    assert.ok(Math.abs(len - 1) < 1e-5);
    const dot = (c.normals[3 * i] * c.positions[3 * i] + c.normals[3 * i + 1] * c.positions[3 * i + 1]
      + c.normals[3 * i + 2] * c.positions[3 * i + 2]) / r;
    assert.ok(dot > 0.9, `normal off by ${Math.acos(dot)} rad`);
  }
  for (let t = 0; t < c.indices.length; t += 3) {
    const [a, b, d] = c.indices.slice(t, t + 3);
    assert.ok(a !== b && b !== d && a !== d); // no degenerate triangle
  }
  // the coarse surface still encloses about the sphere's area
  const a = meshArea(c.positions, c.indices);
  assert.ok(Math.abs(a - 4 * Math.PI) < 0.1 * 4 * Math.PI, String(a));
});

test('clusterMesh gives null where it would not make the mesh much coarser', () => {
  const s = sphere(10, 20);
  assert.equal(clusterMesh(s.positions, s.normals, s.indices, 1e-6, s.indices.length / 6), null);
  assert.equal(clusterMesh(s.positions, s.normals, s.indices, 0), null);
});
