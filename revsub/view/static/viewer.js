// The page of `revsub view`: renders the meshes revsub sends (three.js, served by revsub),
// listens for new ones (server-sent events), and sends the params' values back.
// Model text (names, messages) only ever reaches the page through textContent.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import {
  clusterCell, clusterMesh, formatNumber, meshArea, meshViews, paramControl, sameControls, snapToStep,
} from './payload.js';

const $ = (id) => document.getElementById(id);
const token = document.querySelector('meta[name="revsub-token"]')?.content ?? '';
// A notebook's copy of the page (revsub.view.show) carries its model in the page itself: no
// server, so nothing to listen to and no params to send
const embedded = document.getElementById('revsub-data');
const BACKGROUND = 0xf4f6fa;
const PALETTE = [0xa8bbd9, 0xd9b48f, 0x9fcfb0, 0xd9a0b8, 0xc7c28a, 0x9ec9d6];

// What the tests read (tests/test_view_browser.py): nothing here is needed by the page itself.
const probe = (window.__revsub = {
  meshRevision: 0, stateRevision: 0, renders: 0, errors: [], times: { module: performance.now() },
});

// -- three.js ------------------------------------------------------------------------------
const container = $('view');
// Two kinds of frame (measured in headless Chromium's software renderer, docs/view.md): while the
// view moves (orbit, pan, zoom, the section slider), one sample a pixel and Lambert shading (a
// shader of our own, `fastMaterial`); once it has been still for SETTLE ms, one frame
// supersampled (SUPERSAMPLE² samples a pixel, which
// smooths the edges as the multisampling that the context leaves out would) with the shading of
// MeshStandardMaterial. Multisampling every frame cost 2.7 times the frame rate at 100k triangles.
const SETTLE = 150;
// A shape of more than PROXY_ABOVE triangles moves as a coarse stand-in of about PROXY_TRIANGLES
// (`clusterMesh`): a software renderer draws some 30 frames/s of that, and the still frame
// shows the full mesh.
const PROXY_ABOVE = 150000;
const PROXY_TRIANGLES = 50000;
const SUPERSAMPLE = 2;
const MAX_BUFFER = 4096; // pixels across the supersampled drawing buffer
// early.js created the canvas and its WebGL context while three.js was still loading (a
// software renderer takes 0.1 s, a fresh browser's first context 0.7 s, docs/view.md); the
// notebook's page has no early.js and lets three.js make its own
const early = window.__revsubEarly;
const renderer = new THREE.WebGLRenderer(early && early.gl
  ? { canvas: early.canvas, context: early.gl }
  : { antialias: false, powerPreference: 'high-performance' });
const displayRatio = Math.min(window.devicePixelRatio || 1, 2);
renderer.localClippingEnabled = true;
// three.js would ask for every program's link status and logs as it first draws with it, each
// a wait for the GPU's side (0.1-0.3 s of the first frame in a software renderer); the page's
// shaders are fixed, and tests/test_view_browser.py sees what they draw
renderer.debug.checkShaderErrors = false;
container.appendChild(renderer.domElement);
probe.times.renderer = performance.now();
const scene = new THREE.Scene();
scene.background = new THREE.Color(BACKGROUND);
const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 1000);
camera.up.set(0, 0, 1); // CAD: z is up
camera.position.set(1, -1.4, 0.9);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = false;
const SKY = 0xffffff, GROUND = 0x7a8496, HEMI = 1.1, HEAD = 2.4;
const HEAD_AT = new THREE.Vector3(-0.5, 0.7, 0); // upper left of the viewer, shining along the view
scene.add(new THREE.HemisphereLight(SKY, GROUND, HEMI));
const headlight = new THREE.DirectionalLight(0xffffff, HEAD);
headlight.position.copy(HEAD_AT);
headlight.target.position.set(0, 0, -1);
camera.add(headlight, headlight.target); // lit from the viewer's side wherever it orbits to

// The material of the frames of a moving view (and so of the first picture): the diffuse light
// of MeshLambertMaterial under these two lights, as a shader of a dozen lines. A software
// renderer compiles each new shader at its first draw: three.js's Lambert shader (every light
// kind, maps and fog in its code) cost 0.19 s more there than this one at load average 6. The
// still frame keeps MeshStandardMaterial. Both lights are fixed in the view: the headlight
// rides with the camera, the hemisphere's sky is world +y (HemisphereLight's default), turned
// into view space before each frame.
const skyDir = { value: new THREE.Vector3(0, 1, 0) };
scene.onBeforeRender = (r, s, cam) => { skyDir.value.set(0, 1, 0).transformDirection(cam.matrixWorldInverse); };
const headDir = HEAD_AT.clone().sub(new THREE.Vector3(0, 0, -1)).normalize(); // towards the light
const FAST_VERTEX = `#include <clipping_planes_pars_vertex>
varying vec3 vNormal;
void main() {
  vNormal = normalMatrix * normal;
  vec4 mvPosition = modelViewMatrix * vec4(position, 1.0);
  gl_Position = projectionMatrix * mvPosition;
  #include <clipping_planes_vertex>
}`;
const FAST_FRAGMENT = `#include <clipping_planes_pars_fragment>
uniform vec3 diffuse, sky, ground, head, skyDir, headDir;
varying vec3 vNormal;
void main() {
  #include <clipping_planes_fragment>
  vec3 n = normalize(vNormal) * (gl_FrontFacing ? 1.0 : -1.0);
  vec3 irradiance = mix(ground, sky, 0.5 * dot(n, skyDir) + 0.5) + max(dot(n, headDir), 0.0) * head;
  gl_FragColor = vec4(irradiance * diffuse * 0.3183098861837907, 1.0); // times 1/π (BRDF_Lambert)
  #include <colorspace_fragment>
}`;
function fastMaterial(colour, side) {
  return new THREE.ShaderMaterial({
    uniforms: {
      diffuse: { value: new THREE.Color(colour) },
      sky: { value: new THREE.Color(SKY).multiplyScalar(HEMI) },
      ground: { value: new THREE.Color(GROUND).multiplyScalar(HEMI) },
      head: { value: new THREE.Color(0xffffff).multiplyScalar(HEAD) },
      skyDir, headDir: { value: headDir },
    },
    vertexShader: FAST_VERTEX, fragmentShader: FAST_FRAGMENT, side, clipping: true, clippingPlanes: clipping,
  });
}
scene.add(camera);
const world = new THREE.Group();
scene.add(world);
// the section's plane (`updateSection`): in every material's clipping planes while it cuts
const plane = new THREE.Plane(new THREE.Vector3(0, -1, 0), 0);
const clipping = [];

// The first picture's shader, compiled now and drawn once on a triangle of no area, while the
// mesh is still being read and built: the GPU's side (another process) compiles it meanwhile,
// and a software renderer builds its drawing code at that first draw, so the first real frame
// finds both ready (from the frame asked for to the frame drawn 0.07-0.13 s sooner here). The
// material stays (never disposed), and with it three.js's compiled program, which every
// shape's fast material of the same kind shares.
function prewarm() {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
  g.setAttribute('normal', new THREE.BufferAttribute(new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1]), 3));
  g.setIndex(new THREE.BufferAttribute(new Uint32Array([0, 1, 2]), 1));
  const mesh = new THREE.Mesh(g, fastMaterial(PALETTE[0], THREE.FrontSide));
  mesh.frustumCulled = false;
  const warmScene = new THREE.Scene();
  warmScene.background = scene.background;
  warmScene.add(mesh);
  renderer.compile(warmScene, camera, scene); // asks for the compiling; waits for nothing
  setTimeout(() => {
    if (!shapes.length) renderer.render(warmScene, camera); // the canvas is blank until then
    g.dispose();
  }, 0);
}

// Frames are drawn only when something changed (nothing runs while the view is idle), at most
// one per animation frame. The kind of frame changes inside the frame's own callback: a change
// of the pixel ratio clears the canvas, which is drawn again before the page is shown.
let renderPending = false;
let moving = false; // the kind of the frames drawn now
let wantMoving = false; // the kind of the next one
let settleTimer = 0;
let afterDraw = []; // called once the next frame drawn is on the screen
function requestRender() {
  if (renderPending) return;
  renderPending = true;
  requestAnimationFrame(() => {
    renderPending = false;
    setMoving(wantMoving);
    const first = afterDraw.length > 0;
    if (first) probe.times.frame ??= performance.now();
    renderer.render(scene, camera);
    probe.renders++;
    if (!first && !moving && probe.times.drawn && probe.times.still === undefined) {
      // the first fine frame (benchmarks): on the screen once the GPU has drawn it
      const gl = renderer.getContext();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
      probe.times.still = performance.now();
    }
    if (first) {
      probe.times.rendered ??= performance.now(); // three.js is done; the GPU may not be
      const waiting = afterDraw;
      afterDraw = [];
      // the next animation frame starts once this one is handed to the compositor; reading
      // one pixel back waits until the GPU (or SwiftShader) has drawn it
      requestAnimationFrame(() => {
        probe.times.next ??= performance.now();
        const gl = renderer.getContext();
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
        for (const done of waiting) done();
      });
    }
  });
}
// a promise of the moment the next frame drawn is on the screen
const drawn = () => new Promise((done) => { afterDraw.push(done); requestRender(); });
function stillRatio() {
  const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
  return Math.max(displayRatio, Math.min(displayRatio * SUPERSAMPLE, MAX_BUFFER / Math.max(w, h)));
}
// the fast frames while the view moves, and the fine one once it has been still for SETTLE ms;
// `proxies` false keeps the full meshes in the fast frames (for benchmarks)
let proxies = true;
function setMoving(on, withProxies = true) {
  if (on === moving && withProxies === proxies) return;
  moving = on;
  proxies = withProxies;
  resize();
  world.traverse((o) => {
    const u = o.userData;
    if (u.fine) o.material = on ? u.fast : u.fine;
    if (u.proxy) o.geometry = on && proxies ? u.proxy : u.geometry;
  });
}
function requestMovingRender() {
  wantMoving = true;
  clearTimeout(settleTimer);
  settleTimer = setTimeout(() => { wantMoving = false; requestRender(); }, SETTLE);
  requestRender();
}
controls.addEventListener('change', requestMovingRender);
// The canvas takes its size now, before any frame (the observer's first call comes only after
// the first animation frame, which would be drawn at the canvas's default 300×150 and then
// again: a whole frame more before the first picture). A resize reallocates and clears the
// drawing buffer, so it happens only when the size or the pixel ratio changed.
let drawnSize = '';
function resize() {
  const w = Math.max(1, container.clientWidth), h = Math.max(1, container.clientHeight);
  const ratio = moving ? displayRatio : stillRatio();
  const key = `${w}x${h}@${ratio}`;
  if (key === drawnSize) return false;
  drawnSize = key;
  renderer.setPixelRatio(ratio);
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  return true;
}
moving = true; // the first frame is a moving one (requestMovingRender): its size at once
resize();
prewarm();
new ResizeObserver(() => { if (resize()) requestRender(); }).observe(container);

// -- the section cut -----------------------------------------------------------------------
let materials = [];
function updateSection(dragged = false) {
  const on = $('section').checked;
  clipping.length = 0;
  const box = shownBox();
  if (on && !box.isEmpty()) {
    const axis = { x: 0, y: 1, z: 2 }[$('section-axis').value];
    const t = Number($('section-at').value) / 1000;
    const lo = box.min.getComponent(axis), hi = box.max.getComponent(axis);
    // three.js keeps the points with n·p + constant ≥ 0: keep the half away from the camera,
    // so that the cut faces the viewer (Flip keeps the other half)
    const toward = camera.position.getComponent(axis) - controls.target.getComponent(axis);
    const sign = (toward > 0 ? -1 : 1) * ($('section-flip').checked ? -1 : 1);
    const n = new THREE.Vector3().setComponent(axis, sign);
    plane.normal.copy(n);
    plane.constant = -n.getComponent(axis) * (lo + t * (hi - lo));
    clipping.push(plane);
  }
  for (const m of materials) m.needsUpdate = true;
  world.traverse((o) => { if (o.userData.onlyWhenCut) o.visible = on; });
  if (dragged) requestMovingRender(); else requestRender();
}
for (const id of ['section', 'section-axis', 'section-flip']) {
  $(id).addEventListener('input', () => updateSection());
}
$('section-at').addEventListener('input', () => updateSection(true)); // dragged: moving frames

// -- the shapes ----------------------------------------------------------------------------
let shapes = []; // {name, group, cage}
function disposeWorld() {
  world.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.userData.geometry) o.userData.geometry.dispose();
    if (o.userData.proxy) o.userData.proxy.dispose();
  });
  for (const m of materials) m.dispose();
  materials = [];
  world.clear();
  shapes = [];
}

function buildWorld(mesh, buffer) {
  const built = mesh.shapes.map((s) => ({ s, v: meshViews(buffer, s) })); // throws before any change
  const hidden = new Set(shapes.filter((x) => !x.group.visible).map((x) => x.name));
  disposeWorld();
  const cageOn = $('cage').checked;
  built.forEach(({ s, v }, i) => {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(v.positions, 3));
    if (v.normals) geometry.setAttribute('normal', new THREE.BufferAttribute(v.normals, 3));
    geometry.setIndex(new THREE.BufferAttribute(v.indices, 1));
    if (!v.normals) geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    let proxy = null;
    if (s.triangles > PROXY_ABOVE) {
      const normals = geometry.getAttribute('normal').array;
      const coarse = clusterMesh(v.positions, normals, v.indices,
        clusterCell(meshArea(v.positions, v.indices), PROXY_TRIANGLES), s.triangles / 2);
      if (coarse) {
        proxy = new THREE.BufferGeometry();
        proxy.setAttribute('position', new THREE.BufferAttribute(coarse.positions, 3));
        proxy.setAttribute('normal', new THREE.BufferAttribute(coarse.normals, 3));
        proxy.setIndex(new THREE.BufferAttribute(coarse.indices, 1));
        proxy.boundingSphere = geometry.boundingSphere.clone();
      }
    }
    const colour = PALETTE[i % PALETTE.length];
    const front = new THREE.MeshStandardMaterial({
      color: colour, roughness: 0.45, metalness: 0.05, side: THREE.FrontSide, clippingPlanes: clipping,
    });
    // a solid's inside is only seen through the section: a flat colour reads as the cut wall;
    // a surface's back is its other side, shaded in a warmer tone
    const back = s.kind === 'solid'
      ? new THREE.MeshBasicMaterial({ color: 0xc0504d, side: THREE.BackSide, clippingPlanes: clipping })
      : new THREE.MeshStandardMaterial({ color: 0xe0c8a4, roughness: 0.6, side: THREE.BackSide, clippingPlanes: clipping });
    // the same colours, shaded without specular light, for the frames of a moving view
    const fastFront = fastMaterial(colour, THREE.FrontSide);
    const fastBack = s.kind === 'solid' ? back : fastMaterial(0xe0c8a4, THREE.BackSide);
    materials.push(front, back, fastFront);
    if (fastBack !== back) materials.push(fastBack);
    const group = new THREE.Group();
    group.position.set(s.center[0], s.center[1], s.center[2]); // float64 centre, float32 offsets
    const shown = moving && proxies && proxy ? proxy : geometry;
    const frontMesh = new THREE.Mesh(shown, moving ? fastFront : front);
    frontMesh.userData = { fine: front, fast: fastFront, geometry, proxy };
    const backMesh = new THREE.Mesh(shown, moving ? fastBack : back);
    Object.assign(backMesh.userData, { fine: back, fast: fastBack, geometry, proxy });
    // a closed solid's back faces are never seen unless it is cut: not drawn until then (it
    // halves the work of every frame)
    backMesh.userData.onlyWhenCut = s.kind === 'solid';
    backMesh.visible = s.kind !== 'solid' || $('section').checked;
    group.add(frontMesh, backMesh);
    let cage = null;
    if (v.cage) {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(v.cage, 3));
      const seen = new THREE.LineBasicMaterial({ color: 0x1a1f33, transparent: true, opacity: 0.85 });
      const behind = new THREE.LineBasicMaterial({ color: 0x1a1f33, transparent: true, opacity: 0.18, depthTest: false });
      materials.push(seen, behind);
      cage = new THREE.Group();
      cage.add(new THREE.LineSegments(g, behind), new THREE.LineSegments(g, seen));
      cage.visible = cageOn;
      group.add(cage);
    }
    group.visible = !hidden.has(s.name);
    world.add(group);
    shapes.push({ name: s.name, group, cage, info: s, proxy: proxy ? proxy.index.count / 3 : 0 });
  });
  probe.proxies = shapes.map((x) => x.proxy); // triangles of each stand-in (0: none)
  showShapeList(mesh);
  updateSection();
}

function showShapeList(mesh) {
  const list = $('shapes');
  list.replaceChildren();
  shapes.forEach((x, i) => {
    const li = document.createElement('li');
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = x.group.visible;
    box.addEventListener('input', () => { x.group.visible = box.checked; updateSection(); });
    const swatch = document.createElement('span');
    swatch.className = 'swatch';
    swatch.style.background = `#${PALETTE[i % PALETTE.length].toString(16).padStart(6, '0')}`;
    const [lo, hi] = x.info.bbox;
    const size = hi.map((h, k) => formatNumber(h - lo[k])).join(' × ');
    label.append(box, swatch, document.createTextNode(
      `${x.name} (${x.info.kind}, ${x.info.triangles.toLocaleString('en')} triangles)`));
    const dims = document.createElement('div');
    dims.className = 'note';
    dims.textContent = `${size}${mesh.units ? ` ${mesh.units}` : ''}`;
    label.append(dims);
    li.append(label);
    list.append(li);
  });
  if (!shapes.length) list.textContent = 'no solids or surfaces';
}

$('cage').addEventListener('input', () => {
  for (const x of shapes) if (x.cage) x.cage.visible = $('cage').checked;
  requestRender();
});

function shownBox() {
  const box = new THREE.Box3();
  for (const x of shapes) {
    if (!x.group.visible) continue;
    const [lo, hi] = x.info.bbox;
    box.union(new THREE.Box3(new THREE.Vector3(...lo), new THREE.Vector3(...hi)));
  }
  return box;
}

function fit() {
  const box = shownBox();
  if (box.isEmpty()) return;
  const sphere = box.getBoundingSphere(new THREE.Sphere());
  const r = Math.max(sphere.radius, 1e-9);
  const dir = camera.position.clone().sub(controls.target);
  if (dir.lengthSq() === 0) dir.set(1, -1.4, 0.9);
  dir.normalize();
  const half = THREE.MathUtils.degToRad(camera.fov / 2);
  const dist = (r / Math.sin(Math.min(half, half * camera.aspect))) * 1.08;
  controls.target.copy(sphere.center);
  camera.position.copy(sphere.center).addScaledVector(dir, dist);
  camera.near = dist / 100;
  camera.far = dist * 100;
  camera.updateProjectionMatrix();
  controls.update();
  requestRender();
}
$('fit').addEventListener('click', fit);

// the standard views of `revsub render`: iso, front (looking along +y, z up), top (down -z)
const VIEWS = { iso: [1, -1.4, 0.9], front: [0, -1, 0], top: [0, -1e-6, 1] };
function setView(name) {
  camera.position.copy(controls.target).add(new THREE.Vector3(...VIEWS[name]));
  fit();
}
for (const b of document.querySelectorAll('.view-dir')) {
  b.addEventListener('click', () => setView(b.dataset.view));
}
window.addEventListener('keydown', (e) => {
  if (e.key === 'f' && !(e.target instanceof HTMLInputElement)) fit();
});

// -- params --------------------------------------------------------------------------------
let paramRows = null;
const controlsByName = new Map();
let pending = {};
let sendTimer = null;
let dragging = null;

async function post(path, body) {
  const r = await fetch(path, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', 'X-Revsub-Token': token },
    body: JSON.stringify(body),
  });
  const answer = await r.json().catch(() => ({ ok: false, message: `HTTP ${r.status}` }));
  if (!answer.ok) throw new Error(answer.message || `HTTP ${r.status}`);
  return answer;
}

function queueValue(name, value) {
  pending[name] = value;
  clearTimeout(sendTimer);
  // a slider sends while it is dragged, at most every 40 ms; the server merges what it cannot
  // build at once
  sendTimer = setTimeout(() => {
    const values = pending;
    pending = {};
    post('/api/params', { values }).catch((e) => note(`params: ${e.message}`));
  }, 40);
}

function showParams(rows) {
  const box = $('params');
  if (sameControls(paramRows, rows)) {
    for (const row of rows) {
      const c = controlsByName.get(row.name);
      if (c && dragging !== row.name && c.input !== document.activeElement) c.set(row.value);
    }
    paramRows = rows;
    return;
  }
  paramRows = rows;
  controlsByName.clear();
  box.replaceChildren();
  if (!rows.length) { box.textContent = 'no params'; return; }
  let group = '';
  for (const row of rows) {
    const c = paramControl(row);
    if (c.group && c.group !== group) {
      group = c.group;
      const g = document.createElement('div');
      g.className = 'group';
      g.textContent = group;
      box.append(g);
    }
    const div = document.createElement('div');
    div.className = 'param';
    const label = document.createElement('label');
    const name = document.createElement('span');
    name.className = 'name';
    name.textContent = c.name;
    label.append(name);
    const input = document.createElement('input');
    input.type = c.kind === 'slider' ? 'range' : 'number';
    input.step = String(c.step);
    input.dataset.param = c.name;
    if (c.kind === 'slider') {
      input.min = String(c.min);
      input.max = String(c.max);
      const out = document.createElement('output');
      label.append(out);
      const set = (v) => { input.value = String(v); out.textContent = formatNumber(v); };
      set(c.value);
      input.addEventListener('pointerdown', () => { dragging = c.name; });
      input.addEventListener('pointerup', () => { dragging = null; });
      input.addEventListener('input', () => {
        const v = snapToStep(input.value, c);
        out.textContent = formatNumber(v);
        queueValue(c.name, v);
      });
      controlsByName.set(c.name, { input, set });
    } else {
      input.value = String(c.value);
      input.addEventListener('change', () => {
        const v = snapToStep(input.value, c);
        if (v === null) { note(`${c.name}: not a number`); return; }
        queueValue(c.name, v);
      });
      controlsByName.set(c.name, { input, set: (v) => { input.value = String(v); } });
    }
    div.append(label, input);
    if (c.description) {
      const d = document.createElement('div');
      d.className = 'desc';
      d.textContent = c.description;
      div.append(d);
      input.title = c.description;
    }
    box.append(div);
  }
}

$('reset').addEventListener('click', () => {
  pending = {};
  post('/api/params', { values: {}, reset: true }).catch((e) => note(`reset: ${e.message}`));
});
$('save-set').addEventListener('click', () => {
  const name = $('set-name').value.trim();
  if (!name) { note('give the set a name first'); return; }
  post('/api/save-set', { name }).then((a) => note(`saved set ${name} in ${a.file}`),
    (e) => note(`not saved: ${e.message}`));
});

function note(text) { $('save-result').textContent = text; }

// -- the state from the server ---------------------------------------------------------------
let shownMesh = 0;
let fitted = false;
let latest = null;
let working = false;

async function apply(state) {
  if (probe.instance && probe.instance !== state.instance) {
    location.reload(); // a new server on this port: its page has its own token
    return;
  }
  probe.instance = state.instance;
  probe.stateRevision = state.revision;
  $('file').textContent = state.file;
  document.title = `${state.file} · revsub view`;
  const status = $('status');
  status.classList.toggle('error', state.status !== 'ok');
  if (state.status === 'ok' && state.mesh) {
    const tris = state.mesh.shapes.reduce((n, s) => n + s.triangles, 0);
    const ms = Math.round(1000 * ((state.timing.build || 0) + (state.timing.encode || 0)));
    status.textContent = `${tris.toLocaleString('en')} triangles · built in ${ms} ms`;
  } else if (state.status === 'missing') {
    status.textContent = 'the file is missing: showing the last good model';
  } else if (state.status === 'error') {
    status.textContent = state.mesh ? 'error: showing the last good model' : 'error';
  }
  if (state.building) status.textContent += ' · building…';
  $('error').hidden = !state.message;
  $('error-text').textContent = state.message || '';
  showParams(state.params || []);
  if (state.mesh && state.mesh.revision !== shownMesh) {
    const t = (probe.last = { state: performance.now() });
    const buffer = await loadMesh(state.mesh);
    if (buffer === null) return; // replaced by a newer one meanwhile: its event follows
    probe.times.fetched ??= performance.now();
    t.fetched = performance.now();
    buildWorld(state.mesh, buffer);
    t.built = performance.now();
    probe.times.built ??= t.built;
    shownMesh = state.mesh.revision;
    if (!fitted) { fitted = true; fit(); }
    requestMovingRender(); // a fast first picture of the new mesh, the fine one SETTLE ms later
    await drawn(); // the picture of this revision is on the screen
    probe.times.drawn ??= performance.now();
    t.drawn = performance.now();
    probe.meshRevision = shownMesh;
  }
}

let embeddedMesh = null;
let earlyMesh = null; // {revision, buffer: a promise} that early.js asked for
async function loadMesh(mesh) {
  if (embeddedMesh !== null) return embeddedMesh;
  if (earlyMesh !== null && earlyMesh.revision === mesh.revision) return earlyMesh.buffer;
  const r = await fetch(mesh.url);
  return r.ok ? r.arrayBuffer() : null;
}

// one state at a time, always the newest: a burst of saves shows the last one
async function pump() {
  if (working) return;
  working = true;
  try {
    while (latest) {
      const s = latest;
      latest = null;
      try { await apply(s); } catch (e) { probe.errors.push(String(e)); note(String(e)); }
    }
  } finally {
    working = false;
  }
}

if (embedded) {
  const data = JSON.parse(embedded.textContent);
  const bytes = Uint8Array.from(atob(data.mesh), (c) => c.charCodeAt(0));
  embeddedMesh = bytes.buffer;
  $('params-section').hidden = true;
  latest = data.state;
  pump();
} else {
  // early.js asked for the first state and its mesh while three.js was loading: show them at
  // once unless the event stream's first state came first
  if (early) {
    early.first.then((e) => {
      if (!e || probe.stateRevision || latest) return;
      if (e.mesh) earlyMesh = e.mesh;
      probe.times.state ??= performance.now();
      latest = e.state;
      pump();
    });
  }
  const events = new EventSource('/api/events');
  events.addEventListener('state', (e) => {
    probe.times.state ??= performance.now();
    latest = JSON.parse(e.data);
    pump();
  });
  events.addEventListener('error', () => {
    if (events.readyState !== EventSource.OPEN) {
      $('status').textContent = 'disconnected from revsub view (is it still running?); retrying…';
      $('status').classList.add('error');
    }
  });
}

// Pixels of the current picture, for the tests: how many differ from the background, and
// their bounding box (in drawing-buffer pixels, y up).
// `moving`: of a frame drawn as while the view moves (then the still frame follows).
probe.pixels = (moving = false) => {
  clearTimeout(settleTimer); // the picture as it is once still, unless asked for a moving one
  wantMoving = false;
  setMoving(moving);
  renderer.render(scene, camera);
  if (moving) requestMovingRender();
  const gl = renderer.getContext();
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const px = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
  // the background hex is sRGB, and so is the drawing buffer
  const ref = [(BACKGROUND >> 16) & 255, (BACKGROUND >> 8) & 255, BACKGROUND & 255];
  let covered = 0, x0 = w, x1 = -1, y0 = h, y1 = -1, red = 0;
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const i = 4 * (y * w + x);
      const d = Math.abs(px[i] - ref[0]) + Math.abs(px[i + 1] - ref[1]) + Math.abs(px[i + 2] - ref[2]);
      if (d > 24) {
        covered++;
        if (x < x0) x0 = x; if (x > x1) x1 = x; if (y < y0) y0 = y; if (y > y1) y1 = y;
        if (px[i] > 150 && px[i + 1] < 110 && px[i + 2] < 110) red++;
      }
    }
  }
  return { width: w, height: h, covered, red, box: [x0, y0, x1, y1] };
};
// Frames per second of an orbit (for benchmarks): `frames` renders, each turned by 2°, the GPU
// (or SwiftShader) waited for at every frame by reading one pixel back; drawn as `mode` says:
// 'moving' as the frames of a moving view are (a large shape's stand-in), 'full' the same with
// the full meshes, 'still' as the fine frame of a still view.
probe.orbit = (frames = 60, mode = 'moving') => {
  const gl = renderer.getContext();
  const px = new Uint8Array(4);
  const axis = new THREE.Vector3(0, 0, 1);
  clearTimeout(settleTimer);
  wantMoving = false;
  setMoving(mode !== 'still', mode === 'moving');
  const t0 = performance.now();
  for (let i = 0; i < frames; i++) {
    camera.position.sub(controls.target).applyAxisAngle(axis, Math.PI / 90).add(controls.target);
    camera.lookAt(controls.target);
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  }
  const fps = (1000 * frames) / (performance.now() - t0);
  controls.update();
  setMoving(true);
  requestMovingRender(); // a moving frame, then the still one
  return fps;
};
