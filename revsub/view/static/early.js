// revsub view: ask for the first state and its mesh as soon as the page starts, so that they
// arrive while three.js loads (viewer.js takes them from window.__revsubEarly; the event
// stream brings every later state). Not part of the notebook's page, which embeds both.
window.__revsubEarly = fetch('/api/state', { cache: 'no-store' })
  .then((r) => (r.ok ? r.json() : null))
  .then((state) => {
    if (!state) return null;
    const m = state.mesh;
    const buffer = m ? fetch(m.url).then((r) => (r.ok ? r.arrayBuffer() : null)) : null;
    return { state, mesh: m ? { revision: m.revision, buffer } : null };
  })
  .catch(() => null);
