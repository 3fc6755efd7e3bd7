// The parts of the viewer that need no browser: reading the mesh block that revsub sends
// (revsub/view/payload.py describes it) and the model of a param's control. Tested by
// tests/view_js/payload.test.mjs under node.

// The typed arrays of one shape, as views on the block (no copy). Throws an Error naming the
// problem when the JSON and the block disagree (a truncated download, a mismatched revision).
export function meshViews(buffer, shape) {
  const a = shape.arrays || {};
  const view = (key, Type, multiple) => {
    const e = a[key];
    if (e === undefined) return null;
    const { offset, count } = e;
    if (!Number.isInteger(offset) || !Number.isInteger(count) || offset < 0 || count < 0) {
      throw new Error(`${shape.name}: bad ${key} entry`);
    }
    if (offset % Type.BYTES_PER_ELEMENT !== 0) throw new Error(`${shape.name}: ${key} misaligned`);
    if (offset + count * Type.BYTES_PER_ELEMENT > buffer.byteLength) {
      throw new Error(`${shape.name}: ${key} runs past the end of the mesh data`);
    }
    if (count % multiple !== 0) throw new Error(`${shape.name}: ${key} is not a whole number of items`);
    return new Type(buffer, offset, count);
  };
  const positions = view('positions', Float32Array, 3);
  const normals = view('normals', Float32Array, 3);
  const indices = view('indices', Uint32Array, 3);
  const cage = view('cage', Float32Array, 6);
  if (positions === null || indices === null) throw new Error(`${shape.name}: no positions or triangles`);
  const n = positions.length / 3;
  if (n !== shape.vertices) throw new Error(`${shape.name}: ${n} vertices, expected ${shape.vertices}`);
  if (indices.length / 3 !== shape.triangles) {
    throw new Error(`${shape.name}: ${indices.length / 3} triangles, expected ${shape.triangles}`);
  }
  if (normals !== null && normals.length !== positions.length) throw new Error(`${shape.name}: normals do not match positions`);
  let max = 0;
  for (let i = 0; i < indices.length; i++) if (indices[i] > max) max = indices[i];
  if (indices.length && max >= n) throw new Error(`${shape.name}: a triangle names vertex ${max} of ${n}`);
  return { positions, normals, indices, cage };
}

const finite = (v) => typeof v === 'number' && Number.isFinite(v);

// Round away the float noise of LO + k*STEP (0.1 + 2*0.1 = 0.30000000000000004).
export function tidy(v) {
  return v === 0 ? 0 : Number.parseFloat(v.toPrecision(12));
}

// The control of one param row ({name, value, min?, max?, step?, description?, group?}):
// a slider when it has a range (min < max), else a number box.
export function paramControl(row) {
  const slider = finite(row.min) && finite(row.max) && row.min < row.max;
  const c = {
    name: String(row.name),
    value: Number(row.value),
    description: row.description === undefined ? '' : String(row.description),
    group: row.group === undefined ? '' : String(row.group),
    kind: slider ? 'slider' : 'number',
  };
  if (slider) {
    c.min = row.min;
    c.max = row.max;
    // without a step, a hundredth of the range: fine enough to drag, coarse enough to build
    c.step = finite(row.step) && row.step > 0 ? row.step : tidy((row.max - row.min) / 100);
    c.declaredStep = finite(row.step) && row.step > 0;
  } else {
    c.step = finite(row.step) && row.step > 0 ? row.step : 'any';
  }
  return c;
}

// A value as the model accepts it: within the range, and on the step grid from min when the
// param declares a step (contract 7.4: off the grid is an error).
export function snapToStep(value, control) {
  let v = Number(value);
  if (!Number.isFinite(v)) return null;
  if (control.kind === 'slider') {
    v = Math.min(control.max, Math.max(control.min, v));
    if (control.declaredStep) {
      const k = Math.round((v - control.min) / control.step);
      v = control.min + k * control.step;
      if (v > control.max + 1e-12 * Math.abs(control.max)) v -= control.step;
    }
  }
  return tidy(v);
}

// A number as a user reads it: up to 6 significant digits, no exponent for ordinary sizes.
export function formatNumber(v) {
  if (!Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e7 || a < 1e-4)) return v.toExponential(4);
  return String(Number.parseFloat(v.toPrecision(6)));
}

// Whether two param lists need different controls (names, kinds or ranges changed): the page
// rebuilds its controls then, and otherwise only updates their values (a slider being dragged
// keeps its place).
export function sameControls(a, b) {
  if (!a || !b || a.length !== b.length) return false;
  return a.every((r, i) => {
    const s = b[i];
    return r.name === s.name && r.min === s.min && r.max === s.max && r.step === s.step &&
      r.description === s.description && r.group === s.group;
  });
}

// A coarse stand-in of a large mesh, drawn while the view moves (the full mesh is drawn once it
// is still): vertex clustering (Rossignac and Borrel). The bounding box is cut into cubes of
// side `cell`; the vertices in one cube become one, at their mean position with their normals'
// mean direction; a triangle that loses a corner that way is dropped. O(vertices + triangles),
// one pass each, with no per-vertex objects. Returns { positions, normals, indices } (Float32,
// Float32, Uint32 arrays) or null if it would not have fewer than `most` triangles.
export function clusterMesh(positions, normals, indices, cell, most = Infinity) {
  const n = positions.length / 3;
  const lo = [Infinity, Infinity, Infinity];
  for (let i = 0; i < n; i++) {
    for (let k = 0; k < 3; k++) lo[k] = Math.min(lo[k], positions[3 * i + k]);
  }
  if (!(cell > 0) || n === 0) return null;
  const ids = new Map(); // cube key -> cluster number
  const of = new Uint32Array(n); // vertex -> cluster number
  const sums = [];
  for (let i = 0; i < n; i++) {
    const x = positions[3 * i], y = positions[3 * i + 1], z = positions[3 * i + 2];
    // cube coordinates stay below 2^20 each for the cell sizes used (extent / cell < 1e6)
    const key = (Math.floor((x - lo[0]) / cell) * 1048576 + Math.floor((y - lo[1]) / cell))
      * 1048576 + Math.floor((z - lo[2]) / cell);
    let c = ids.get(key);
    if (c === undefined) {
      c = ids.size;
      ids.set(key, c);
      sums.push(0, 0, 0, 0, 0, 0, 0);
    }
    of[i] = c;
    const s = 7 * c;
    sums[s] += x; sums[s + 1] += y; sums[s + 2] += z;
    if (normals) {
      sums[s + 3] += normals[3 * i]; sums[s + 4] += normals[3 * i + 1]; sums[s + 5] += normals[3 * i + 2];
    }
    sums[s + 6] += 1;
  }
  const m = ids.size;
  let kept = 0;
  const out = new Uint32Array(indices.length);
  for (let t = 0; t < indices.length; t += 3) {
    const a = of[indices[t]], b = of[indices[t + 1]], c = of[indices[t + 2]];
    if (a === b || b === c || a === c) continue;
    out[kept++] = a; out[kept++] = b; out[kept++] = c;
  }
  if (kept / 3 >= Math.min(most, indices.length / 3)) return null;
  const pos = new Float32Array(3 * m);
  const nor = new Float32Array(3 * m);
  for (let c = 0; c < m; c++) {
    const s = 7 * c, w = sums[s + 6];
    pos[3 * c] = sums[s] / w; pos[3 * c + 1] = sums[s + 1] / w; pos[3 * c + 2] = sums[s + 2] / w;
    const len = Math.hypot(sums[s + 3], sums[s + 4], sums[s + 5]);
    if (len > 0) {
      nor[3 * c] = sums[s + 3] / len; nor[3 * c + 1] = sums[s + 4] / len; nor[3 * c + 2] = sums[s + 5] / len;
    } else {
      nor[3 * c + 2] = 1; // the two sides of a wall thinner than a cube: any direction
    }
  }
  return { positions: pos, normals: nor, indices: out.slice(0, kept) };
}

// The area of a triangle mesh (positions (N, 3), indices (F, 3), flat arrays).
export function meshArea(positions, indices) {
  let area = 0;
  for (let t = 0; t < indices.length; t += 3) {
    const a = 3 * indices[t], b = 3 * indices[t + 1], c = 3 * indices[t + 2];
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    area += Math.hypot(uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx) / 2;
  }
  return area;
}

// The cube side for `clusterMesh` that leaves about `target` triangles of a surface of `area`:
// about one coarse vertex per cube the surface crosses (area / side² of them), and twice as
// many triangles as vertices.
export function clusterCell(area, target) {
  return area > 0 && target > 0 ? Math.sqrt((2 * area) / target) : 0;
}
