// revsub view: what the page starts before three.js has loaded (viewer.js takes it from
// window.__revsubEarly; not part of the notebook's page, which embeds its mesh):
// - `first`: the state the server put in the page (#revsub-state) and its mesh, whose download
//   the page's <link rel="preload"> started as the page arrived; the event stream brings every
//   later state;
// - `canvas` and `gl`: the WebGL context three.js will draw with, made now (it takes 0.1 s in a
//   software renderer and 0.7 s as a fresh browser's first, docs/view.md) while three.js is
//   still being fetched and compiled on other threads. The attributes are WebGLRenderer's
//   for { antialias: false, powerPreference: 'high-performance' }, alpha aside: an opaque
//   canvas (the page always draws its background).
(() => {
  let state = null;
  try {
    state = JSON.parse(document.getElementById('revsub-state').textContent);
  } catch (e) {
    state = null; // the event stream's first state follows
  }
  const m = state && state.mesh;
  // the same request as the preload's (same URL, same credentials), so it takes its response
  const buffer = m ? fetch(m.url).then((r) => (r.ok ? r.arrayBuffer() : null)).catch(() => null) : null;
  const first = Promise.resolve(state ? { state, mesh: m ? { revision: m.revision, buffer } : null } : null);
  const canvas = document.createElement('canvas');
  let gl = null;
  try {
    gl = canvas.getContext('webgl2', {
      alpha: false, depth: true, stencil: false, antialias: false, premultipliedAlpha: true,
      preserveDrawingBuffer: false, powerPreference: 'high-performance',
      failIfMajorPerformanceCaveat: false,
    });
  } catch (e) {
    gl = null; // three.js tries again, and says why it cannot
  }
  if (gl) {
    // What three.js's WebGLRenderer asks of a new context (r187: WebGLExtensions.init,
    // WebGLCapabilities, WebGLState, WebGLPrograms), asked now: each is a round trip to the GPU
    // process that waits for it (10-40 ms each on a busy machine), and the browser keeps the
    // answers, so three.js's own questions cost nothing once its modules have loaded.
    for (const name of ['EXT_color_buffer_float', 'WEBGL_clip_cull_distance', 'OES_texture_float_linear',
      'EXT_color_buffer_half_float', 'WEBGL_multisampled_render_to_texture', 'WEBGL_render_shared_exponent',
      'KHR_parallel_shader_compile']) gl.getExtension(name);
    for (const p of [gl.VERSION, gl.SCISSOR_BOX, gl.VIEWPORT, gl.MAX_SAMPLES, gl.SAMPLES]) gl.getParameter(p);
    for (const shader of [gl.VERTEX_SHADER, gl.FRAGMENT_SHADER]) {
      for (const precision of [gl.HIGH_FLOAT, gl.MEDIUM_FLOAT]) gl.getShaderPrecisionFormat(shader, precision);
    }
  }
  window.__revsubEarly = { first, canvas: gl ? canvas : null, gl };
})();
