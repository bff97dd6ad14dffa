// gesturec monitor: shows one teaching session's live events (docs/monitor.md).
// Everything that matters (tokens, what next, program, listing, diagnostics)
// is DOM text; the canvas and the SVG scene view only illustrate it.
'use strict';

const SVGNS = 'http://www.w3.org/2000/svg';
const HAND_CONNECTIONS = [[0, 1], [1, 2], [2, 3], [3, 4], [0, 5], [5, 6], [6, 7], [7, 8], [5, 9], [9, 10], [10, 11], [11, 12],
  [9, 13], [13, 14], [14, 15], [15, 16], [13, 17], [0, 17], [17, 18], [18, 19], [19, 20]];
const $ = (id) => document.getElementById(id);

const state = {
  config: null,
  ws: null,
  events: 0,
  hands: new Map(), // hand id -> last pose event
  ir: null,
  bt: null,
  trace: [],
  objectAt: new Map(), // object id -> [x, y] now shown
  objectHome: new Map(),
  camera: false,
  pointing: false,
};

function page(x, y) { return [-y * 1000, -x * 1000]; }

function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function svgEl(tag, attrs) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  return e;
}

function layer(id) {
  return document.querySelector('#scene-holder svg #' + id);
}

function setStatus(text) { $('status').textContent = text; }

// ---- connection -------------------------------------------------------------

function send(obj) {
  if (state.ws && state.ws.readyState === WebSocket.OPEN) state.ws.send(typeof obj === 'string' ? obj : JSON.stringify(obj));
}

function connect() {
  const ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws');
  state.ws = ws;
  ws.onopen = () => setStatus('connected');
  ws.onclose = () => setStatus('disconnected (reload the page to start a new session)');
  ws.onmessage = (m) => {
    let e;
    try { e = JSON.parse(m.data); } catch (err) { addDiagnostic('error', 'the server sent something that is not JSON'); return; }
    state.events += 1;
    handle(e);
  };
}

// ---- events -----------------------------------------------------------------

function handle(e) {
  switch (e.event) {
    case 'hello':
      setStatus(e.replay ? `session ${e.session}: replaying ${e.replay} at ${e.speed}×` : `session ${e.session}: waiting for landmarks (camera or WebSocket)`);
      $('replay').hidden = !e.replay;
      break;
    case 'started': break;
    case 'pose': showPose(e); break;
    case 'hand_lost': state.hands.delete(e.hand); renderPoses(); break;
    case 'token': addToken(e.token, e.index, ''); break;
    case 'undo': undo(e); break;
    case 'unexpected':
      addToken(e.token, null, 'unexpected');
      addDiagnostic('error', diagnosticText(e.diagnostic));
      break;
    case 'expect': $('next').textContent = e.text; break;
    case 'program': showProgram(e); break;
    case 'resolved': showResolved(e); break;
    case 'diagnostic': addDiagnostic(e.diagnostic.severity, diagnosticText(e.diagnostic)); break;
    case 'reset': clearTeaching(); break;
    case 'finished':
      setStatus(`teaching ended: ${e.tokens} tokens, ${e.complete ? 'a complete program' : 'the program is not complete'}`);
      break;
    case 'frame':
      state.serverFrames = (state.serverFrames || 0) + 1;
      if (!state.camera) drawFrame(e);
      break;
    case 'ray': addTokenRay(e); break;
    case 'artifacts': showArtifacts(e); break;
    case 'error':
      addDiagnostic('error', e.message + (e.diagnostics || []).map((d) => ' — ' + diagnosticText(d)).join(''));
      break;
    default: break;
  }
}

function diagnosticText(d) {
  let s = `${d.severity}[${d.code}]: ${d.message}`;
  for (const l of d.labels || []) {
    const sp = l.span;
    if (sp && sp.kind === 'session') s += ` (at ${sp.t_start.toFixed(2)}–${sp.t_end.toFixed(2)} s: ${l.message})`;
    else if (l.message) s += ` (${l.message})`;
  }
  if (d.help) s += ` — help: ${d.help}`;
  return s;
}

function addDiagnostic(severity, text) {
  const li = el('li', { class: 'diagnostic ' + severity }, text);
  $('diagnostics').appendChild(li);
}

// ---- poses ------------------------------------------------------------------

function showPose(e) {
  state.hands.set(e.hand, e);
  renderPoses();
}

function renderPoses() {
  const box = $('poses');
  box.textContent = '';
  let pointing = false;
  for (const [hand, p] of [...state.hands.entries()].sort((a, b) => a[0] - b[0])) {
    if (p.label === 'point') pointing = true;
    const div = el('div', { class: 'pose', 'data-hand': hand });
    const ring = svgEl('svg', { viewBox: '0 0 44 44', 'aria-hidden': 'true' });
    const c = 2 * Math.PI * 18;
    ring.appendChild(svgEl('circle', { cx: 22, cy: 22, r: 18, fill: 'none', stroke: '#ddd', 'stroke-width': 6 }));
    const prog = Math.max(0, Math.min(1, p.progress || 0));
    ring.appendChild(svgEl('circle', {
      cx: 22, cy: 22, r: 18, fill: 'none', stroke: p.dwell === 'fired' ? '#2e7d32' : '#e69f00', 'stroke-width': 6,
      'stroke-dasharray': `${(prog * c).toFixed(1)} ${c.toFixed(1)}`, transform: 'rotate(-90 22 22)',
    }));
    div.appendChild(ring);
    const text = el('span');
    text.appendChild(el('span', { class: 'label' }, `hand ${hand}: ${p.label}`));
    text.appendChild(document.createTextNode(` ${(p.probability * 100).toFixed(0)}% · ${p.dwell}` +
      (p.dwell_label ? ` ${p.dwell_label} ${(prog * 100).toFixed(0)}%` : '')));
    div.appendChild(text);
    box.appendChild(div);
  }
  state.pointing = pointing;
  if (!pointing) { const g = layer('live-ray'); if (g) g.textContent = ''; }
}

// ---- tokens -----------------------------------------------------------------

function keyword(t) { return t.terminal; }

function payloadText(t) {
  const p = t.payload;
  if (!p || p.kind === 'none') return '';
  if (p.kind === 'width') return ' ' + p.metres.toFixed(3) + ' m';
  if (p.kind === 'deixis') {
    const d = p.deixis;
    if (d.kind === 'object') return ' @' + d.id;
    if (d.kind === 'table') return ` (${d.x.toFixed(2)}, ${d.y.toFixed(2)})`;
    if (d.kind === 'ray') return ' ray';
  }
  return '';
}

function timeText(span) {
  if (span && span.kind === 'session') return span.t_start.toFixed(2) + ' s';
  return '';
}

function addToken(t, index, cls) {
  const li = el('li', { class: 'token ' + cls, 'data-terminal': t.terminal });
  if (index !== null && index !== undefined) li.dataset.index = index;
  if (t.span && t.span.kind === 'session') li.dataset.frame = t.span.frame_start;
  li.appendChild(el('span', { class: 'kw' }, keyword(t) + payloadText(t)));
  const time = timeText(t.span);
  if (time) li.appendChild(el('time', {}, time));
  if (cls === 'unexpected') li.title = 'not possible here: dropped';
  $('ribbon').appendChild(li);
  return li;
}

function undo(e) {
  addToken(e.undo, null, 'undo');
  if (!e.removed) return;
  const items = [...document.querySelectorAll('#ribbon li.token:not(.undone):not(.undo)')];
  const r = e.removed;
  for (let i = items.length - 1; i >= 0; i--) {
    const li = items[i];
    const sameFrame = r.span && r.span.kind === 'session' ? li.dataset.frame === String(r.span.frame_start) : true;
    if (li.dataset.terminal === r.terminal && sameFrame) {
      li.classList.add('undone');
      li.title = 'undone';
      const ray = layer('token-rays') && layer('token-rays').querySelector(`[data-index="${li.dataset.index}"]`);
      if (ray) ray.remove();
      break;
    }
  }
}

function addTokenRay(e) {
  const g = layer('token-rays');
  if (!g) return;
  const [fu, fv] = page(e.from[0], e.from[1]);
  const [tu, tv] = page(e.to[0], e.to[1]);
  const r = svgEl('g', { class: 'token-ray', 'data-index': e.index, 'data-hit': e.hit || '' });
  r.appendChild(svgEl('line', { x1: fu, y1: fv, x2: tu, y2: tv, stroke: '#0072b2', 'stroke-width': 3, 'stroke-opacity': 0.6 }));
  r.appendChild(svgEl('circle', { cx: tu, cy: tv, r: 10, fill: 'none', stroke: '#0072b2', 'stroke-width': 3 }));
  g.appendChild(r);
  const li = document.querySelector(`#ribbon li[data-index="${e.index}"] .kw`);
  if (li && e.hit) li.textContent = li.textContent.replace(/ ray$/, ' → ' + e.hit);
}

// ---- program and result -----------------------------------------------------

function showProgram(e) {
  const pre = $('program');
  pre.textContent = '';
  const lines = (e.text || '').split('\n');
  // the statement being taught: the last line with something missing
  let open = -1;
  lines.forEach((l, i) => { if (l.includes('…')) open = i; });
  lines.forEach((l, i) => {
    if (i > 0) pre.appendChild(document.createTextNode('\n'));
    if (i === open && !e.complete) pre.appendChild(el('mark', {}, l));
    else pre.appendChild(document.createTextNode(l));
  });
  pre.dataset.complete = e.complete ? 'true' : 'false';
}

function showResolved(e) {
  // the diagnostics of the last check replace those of earlier checks
  document.querySelectorAll('#diagnostics li.check').forEach((li) => li.remove());
  for (const d of e.diagnostics || []) {
    const li = el('li', { class: 'diagnostic check ' + d.severity }, diagnosticText(d));
    $('diagnostics').appendChild(li);
  }
  if (e.complete && e.ok && e.listing) {
    $('listing').textContent = e.listing;
    $('listing').dataset.complete = 'true';
  }
}

function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = el('a', { href: url, download: name });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function showArtifacts(e) {
  state.ir = e.ir;
  state.bt = e.bt;
  state.trace = e.trace || [];
  $('download-ir').disabled = false;
  $('download-bt').disabled = false;
  $('simulate').disabled = state.trace.length === 0;
  const moves = layer('moves-layer');
  const groups = layer('groups-layer');
  if (moves) {
    moves.textContent = '';
    for (const m of e.moves) {
      const [fu, fv] = page(m.from[0], m.from[1]);
      const [tu, tv] = page(m.to[0], m.to[1]);
      const g = svgEl('g', { class: 'move' });
      g.appendChild(svgEl('line', { x1: fu, y1: fv, x2: tu, y2: tv, stroke: '#d55e00', 'stroke-width': 6, 'marker-end': 'url(#scene-arrow)' }));
      const title = svgEl('title'); title.textContent = m.label; g.appendChild(title);
      moves.appendChild(g);
    }
  }
  if (groups) {
    groups.textContent = '';
    for (const gr of e.groups) {
      const g = svgEl('g', { class: 'group' });
      for (const p of gr.members) {
        const [u, v] = page(p[0], p[1]);
        g.appendChild(svgEl('circle', { cx: u, cy: v, r: 45, fill: 'none', stroke: '#009e73', 'stroke-width': 4 }));
      }
      const title = svgEl('title'); title.textContent = gr.label; g.appendChild(title);
      groups.appendChild(g);
    }
  }
  const ol = $('trace');
  ol.textContent = '';
  for (const t of state.trace) {
    ol.appendChild(el('li', {}, `step ${t.step}: ${t.object} → (${t.to[0].toFixed(3)}, ${t.to[1].toFixed(3)}) on ${t.on || 'the table'}`));
  }
  for (const d of e.simulation_diagnostics || []) addDiagnostic(d.severity, diagnosticText(d));
  animate();
}

function placeObject(id, xy) {
  const g = document.querySelector(`#scene-holder g.object[data-id="${CSS.escape(id)}"]`);
  const home = state.objectHome.get(id);
  if (!g || !home) return;
  const [hu, hv] = page(home[0], home[1]);
  const [u, v] = page(xy[0], xy[1]);
  g.setAttribute('transform', `translate(${(u - hu).toFixed(1)} ${(v - hv).toFixed(1)})`);
  state.objectAt.set(id, xy);
}

function animate() {
  for (const [id, home] of state.objectHome) placeObject(id, home);
  let i = 0;
  const step = () => {
    if (i >= state.trace.length) return;
    const t = state.trace[i];
    const from = [t.from[0], t.from[1]];
    const to = [t.to[0], t.to[1]];
    const start = performance.now();
    const frame = (now) => {
      const k = Math.min(1, (now - start) / 700);
      placeObject(t.object, [from[0] + (to[0] - from[0]) * k, from[1] + (to[1] - from[1]) * k]);
      if (k < 1) requestAnimationFrame(frame);
      else { i += 1; setTimeout(step, 250); }
    };
    requestAnimationFrame(frame);
  };
  step();
}

function clearTeaching() {
  $('ribbon').textContent = '';
  $('program').textContent = '';
  $('listing').textContent = '(the listing appears when the program is complete)';
  delete $('listing').dataset.complete;
  $('trace').textContent = '';
  $('diagnostics').textContent = '';
  for (const id of ['token-rays', 'moves-layer', 'groups-layer', 'live-ray']) { const g = layer(id); if (g) g.textContent = ''; }
  for (const [id, home] of state.objectHome) placeObject(id, home);
  $('download-ir').disabled = true;
  $('download-bt').disabled = true;
  $('simulate').disabled = true;
}

// ---- drawing ----------------------------------------------------------------

function drawHands(ctx, hands, project) {
  for (const h of hands) {
    const pts = h.landmarks.map(project);
    ctx.strokeStyle = '#7fd3ff';
    ctx.lineWidth = 2;
    for (const [a, b] of HAND_CONNECTIONS) {
      ctx.beginPath(); ctx.moveTo(pts[a][0], pts[a][1]); ctx.lineTo(pts[b][0], pts[b][1]); ctx.stroke();
    }
    ctx.fillStyle = '#ffcc4d';
    for (const p of pts) { ctx.beginPath(); ctx.arc(p[0], p[1], 3, 0, 2 * Math.PI); ctx.fill(); }
  }
}

function drawFrame(e) {
  const canvas = $('skeleton');
  const ctx = canvas.getContext('2d');
  ctx.fillStyle = '#111';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  let project;
  if (e.kind === 'image') {
    project = (p) => [(1 - p[0]) * canvas.width, p[1] * canvas.height];
  } else {
    // workspace metres seen from above, in the scene view's orientation, around the hands
    const all = e.hands.flatMap((h) => h.landmarks);
    const cx = all.reduce((s, p) => s + p[0], 0) / Math.max(1, all.length);
    const cy = all.reduce((s, p) => s + p[1], 0) / Math.max(1, all.length);
    const scale = canvas.height / 0.35;
    project = (p) => [canvas.width / 2 - (p[1] - cy) * scale, canvas.height / 2 - (p[0] - cx) * scale];
  }
  drawHands(ctx, e.hands, project);
  ctx.fillStyle = '#aaa';
  ctx.font = '12px sans-serif';
  ctx.fillText(`t ${e.t.toFixed(2)} s · ${e.hands.length} hand(s)`, 8, 16);
  const g = layer('live-ray');
  if (!g) return;
  g.textContent = '';
  if (!state.pointing) return;
  for (const h of e.hands) {
    if (!h.ray) continue;
    const [fu, fv] = page(h.ray.from[0], h.ray.from[1]);
    const [tu, tv] = page(h.ray.to[0], h.ray.to[1]);
    g.appendChild(svgEl('line', { x1: fu, y1: fv, x2: tu, y2: tv, stroke: '#e7298a', 'stroke-width': 4, 'stroke-dasharray': '10 6' }));
    g.dataset.hit = h.ray.hit || '';
  }
  document.querySelectorAll('#scene-holder g.object.hit').forEach((o) => o.classList.remove('hit'));
  if (g.dataset.hit) {
    const o = document.querySelector(`#scene-holder g.object[data-id="${CSS.escape(g.dataset.hit)}"] polygon`);
    if (o) { o.closest('g').classList.add('hit'); }
  }
}

// ---- camera (MediaPipe Hands in the page) -----------------------------------

function loadScript(src) {
  return new Promise((resolve, reject) => {
    const s = el('script', { src });
    s.onload = resolve;
    s.onerror = () => reject(new Error('cannot load ' + src));
    document.head.appendChild(s);
  });
}

// The WebGL renderer's name when it is a software one (no GPU), else null.
function softwareRenderer() {
  const gl = document.createElement('canvas').getContext('webgl');
  if (!gl) return 'no WebGL';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  // SwiftShader (Chromium), llvmpipe / softpipe (Mesa), Microsoft Basic Render Driver (Windows).
  return /swiftshader|llvmpipe|softpipe|software|basic render/i.test(name) ? name : null;
}

// The landmark model to run, from `gesturec serve --landmark-model`: full (the one the
// real-hand figures are measured with), lite, or auto: full unless WebGL is rendered in
// software, where the full model takes seconds a frame (docs/monitor.md).
function landmarkModel(cfg) {
  if (cfg.name === 'full') return { name: 'full', model_complexity: 1 };
  if (cfg.name === 'lite') return { name: 'lite', model_complexity: 0 };
  const soft = softwareRenderer();
  if (!soft) return { name: 'full', model_complexity: 1 };
  return {
    name: 'lite',
    model_complexity: 0,
    note: `No GPU for WebGL (${soft}): the camera runs MediaPipe's lite landmark model, whose depth runs about 1.5 times deeper than the full model the pose figures are measured with; poses may be recognised less well (gesturec serve --landmark-model full forces the full model)`,
  };
}

async function startCamera() {
  try {
    await loadScript('/mediapipe/hands.js');
    const video = $('video');
    const stream = await navigator.mediaDevices.getUserMedia({ video: { width: 640, height: 480 }, audio: false });
    video.srcObject = stream;
    await video.play();
    state.camera = true;
    send({ control: 'end' });
    send({ control: 'reset' });
    const lm = landmarkModel((state.config && state.config.landmark_model) || { name: 'auto' });
    state.landmarkModel = lm.name;
    if (lm.note) { $('camera-note').textContent = lm.note; $('camera-note').hidden = false; }
    send({ format: 'gesturec-session', version: 1, frame: 'image', image_width: video.videoWidth, image_height: video.videoHeight, source: `browser camera, MediaPipe Hands (${lm.name} landmark model)` });
    const hands = new window.Hands({ locateFile: (f) => '/mediapipe/' + f });
    hands.setOptions({ maxNumHands: 2, modelComplexity: lm.model_complexity, minDetectionConfidence: 0.5, minTrackingConfidence: 0.5 });
    const t0 = performance.now();
    const canvas = $('skeleton');
    canvas.width = video.videoWidth;
    canvas.height = video.videoHeight;
    hands.onResults((r) => {
      const ctx = canvas.getContext('2d');
      ctx.save();
      ctx.translate(canvas.width, 0); ctx.scale(-1, 1);
      ctx.drawImage(r.image, 0, 0, canvas.width, canvas.height);
      ctx.restore();
      const list = (r.multiHandLandmarks || []).map((lm, i) => ({
        landmarks: lm.map((p) => [p.x, p.y, p.z]),
        handedness: ((r.multiHandedness || [])[i] || {}).label,
      }));
      drawHands(ctx, list, (p) => [(1 - p[0]) * canvas.width, p[1] * canvas.height]);
      send({ t: (performance.now() - t0) / 1000, hands: list });
      state.mediapipeFrames = (state.mediapipeFrames || 0) + 1;
      state.mediapipeHands = (state.mediapipeHands || 0) + list.length;
    });
    setStatus(`camera: MediaPipe Hands (${lm.name} landmark model) running in the page`);
    const loop = async () => {
      if (video.readyState >= 2) await hands.send({ image: video });
      requestAnimationFrame(loop);
    };
    loop();
  } catch (err) {
    addDiagnostic('error', 'camera: ' + err.message);
  }
}

// ---- start ------------------------------------------------------------------

async function main() {
  const cfg = await (await fetch('/api/config')).json();
  state.config = cfg;
  $('scene-name').textContent = cfg.scene_name;
  const holder = $('scene-holder');
  holder.innerHTML = cfg.scene_svg;
  const svg = holder.querySelector('svg');
  for (const id of ['groups-layer', 'token-rays', 'moves-layer', 'live-ray']) svg.appendChild(svgEl('g', { id }));
  for (const o of cfg.scene.objects) state.objectHome.set(o.id, [o.center[0], o.center[1]]);
  $('undo').onclick = () => send({ control: 'undo' });
  $('reset').onclick = () => send({ control: 'reset' });
  $('end').onclick = () => send({ control: 'end' });
  $('replay').onclick = () => send({ control: 'replay' });
  $('camera').onclick = () => startCamera();
  $('download-ir').onclick = () => state.ir && download('program.ir.json', state.ir, 'application/json');
  $('download-bt').onclick = () => state.bt && download('program.bt.xml', state.bt, 'application/xml');
  $('simulate').onclick = () => animate();
  connect();
}

window.monitor = { state, send, handle };
main();
