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
