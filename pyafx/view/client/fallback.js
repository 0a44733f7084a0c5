// pyafx view without WebGL2 (imported by viewer.js): frames rendered by the server (pyafx's CPU renderer, the
// same pictures as `pyafx render`), fetched as PNG from api/picture.png. Dragging orbits
// the camera about the default view's target; the time slider and play set the time.
const stage = document.getElementById('stage');
const canvas = document.getElementById('view');
const statusEl = document.getElementById('status');
const timeEl = document.getElementById('time');
const timeLabel = document.getElementById('time-label');
const params = new URLSearchParams(location.search);
const size = params.get('size') ? params.get('size').split('x').map(Number) : null;

canvas.style.display = 'none';
const img = document.createElement('img');
img.id = 'server-frame';
img.alt = 'the scene, rendered by the server';
img.draggable = false;
img.style.cssText = 'display:block;width:100%;height:100%;object-fit:contain;touch-action:none;cursor:grab';
stage.appendChild(img);
const note = 'No WebGL2 in this browser: showing frames rendered by the server (pyafx\'s CPU ' +
  'renderer). Drag to orbit; the slider and \u25B6 set the time.';
statusEl.textContent = note;
document.body.dataset.mode = 'server-frames';
for (const id of ['quality', 'screenshot']) {
  const el = document.getElementById(id);
  if (el) el.disabled = true;
}

const view = { eye: null, target: null, time: parseFloat(params.get('t') || '0'), duration: 0,
  azimuth: 0, elevation: 0, radius: 1 };
let pending = false, again = false;

function pixels() {
  const r = stage.getBoundingClientRect();
  return size || [Math.max(16, Math.round(r.width)) || 512, Math.max(16, Math.round(r.height)) || 512];
}

function eyeFromAngles() {
  const ce = Math.cos(view.elevation);
  const t = view.target;
  return [t[0] + view.radius * ce * Math.sin(view.azimuth), t[1] + view.radius * Math.sin(view.elevation),
          t[2] + view.radius * ce * Math.cos(view.azimuth)];
}

async function draw() {
  if (pending) { again = true; return; }
  pending = true;
  const [w, h] = pixels();
  const q = new URLSearchParams({ t: String(view.time), w: String(w), h: String(h) });
  if (view.eye) { q.set('eye', view.eye.join(',')); q.set('target', view.target.join(',')); }
  try {
    const res = await fetch(`api/picture.png?${q}`);
    if (!res.ok) throw new Error((await res.text()).trim());
    const blob = await res.blob();
    const old = img.src;
    img.src = URL.createObjectURL(blob);
    await img.decode();
    if (old) URL.revokeObjectURL(old);
    img.dataset.frames = String((parseInt(img.dataset.frames || '0', 10)) + 1);
    statusEl.textContent = note;
  } catch (e) {
    statusEl.textContent = `the server could not render this frame: ${e.message}`;
  } finally {
    pending = false;
    if (again) { again = false; draw(); }
  }
}

function setTime(t) {
  view.time = t;
  timeEl.value = String(t);
  timeLabel.textContent = `${t.toFixed(2)} s`;
  draw();
}

async function start() {
  const [w, h] = pixels();
  const v = await (await fetch(`api/view?w=${w}&h=${h}`)).json();
  view.target = v.target;
  const d = v.eye.map((x, i) => x - v.target[i]);
  view.radius = Math.hypot(...d) || 1;
  view.elevation = Math.asin(Math.max(-1, Math.min(1, d[1] / view.radius)));
  view.azimuth = Math.atan2(d[0], d[2]);
  view.duration = v.duration_s;
  timeEl.max = String(Math.max(v.duration_s, 0.001));
  timeEl.step = 'any';
  timeEl.addEventListener('input', () => setTime(parseFloat(timeEl.value)));
  setTime(view.time);
  fetch('api/info').then(r => r.json()).then(s => {
    const body = document.getElementById('info-body');
    body.textContent = s.error ? s.error :
      `${s.format}, ${s.total_nodes} nodes, ${s.routes} routes; AFX: ` +
      ([...new Set((s.afx || []).map(a => a.type))].join(', ') || 'none');
  }).catch(e => { document.getElementById('info-body').textContent = String(e); });
}

let drag = null;
img.addEventListener('pointerdown', e => { drag = [e.clientX, e.clientY]; img.setPointerCapture(e.pointerId); });
img.addEventListener('pointermove', e => {
  if (!drag || !view.target) return;
  const [w] = pixels();
  view.azimuth -= (e.clientX - drag[0]) * 2 * Math.PI / w;
  view.elevation = Math.max(-1.5, Math.min(1.5, view.elevation + (e.clientY - drag[1]) * Math.PI / w));
  drag = [e.clientX, e.clientY];
  view.eye = eyeFromAngles();
  draw();
});
img.addEventListener('pointerup', () => { drag = null; });

let timer = null;
document.getElementById('play').addEventListener('click', () => {
  if (timer) { clearInterval(timer); timer = null; return; }
  timer = setInterval(() => {
    const d = view.duration || 1;
    setTime((view.time + 0.25) % d);
  }, 250);
});

start().catch(e => { statusEl.textContent = String(e); });
