// pyafx view: the browser client. The server sends the scene at time t as one binary
// frame (pyafx/view/payload.py); this draws it as `pyafx render` does: opaque meshes,
// lines and points, EWA splats per DIBR object, then transparent meshes back to front,
// into an offscreen premultiplied-RGBA target that is blitted to the canvas.
import * as THREE from 'three';
import { OrbitControls } from './OrbitControls.js';
import { Splatter } from './splat.js';
import { Environment } from './environment.js';
import { lightUniforms, setLights, meshVertexShader, meshFragmentShader, UNLIT_VS, UNLIT_FS, QUAD_VS, BLIT_FS } from './shaders.js';

THREE.ColorManagement.enabled = false;

const params = new URLSearchParams(location.search);
const canvas = document.getElementById('view');
if (!canvas.getContext('webgl2')) {
  document.getElementById('status').textContent = 'This browser has no WebGL2: pyafx view cannot draw here.';
  throw new Error('no WebGL2');
}
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, alpha: true, premultipliedAlpha: true,
  preserveDrawingBuffer: true });
renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
renderer.autoClear = false;
renderer.sortObjects = false;
const splatter = new Splatter(renderer);
const environment = new Environment(renderer);
const camera = new THREE.PerspectiveCamera(45, 1, 0.1, 100);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
const errors = [];
window.addEventListener('error', e => errors.push(String(e.message)));

const state = {
  frame: null, time: parseFloat(params.get('t') || '0'), playing: false, quality: params.get('quality') || 'ewa',
  fixedSize: params.get('size') ? params.get('size').split('x').map(Number) : null,
  overrides: {},            // morph name -> weights set by the user
  background: null,         // null: the scene's
  firstFrameMs: null, loading: null, cameraFov: Math.PI / 4,
};
let mtGlsl = '';
let target = null;       // what is drawn: premultiplied RGBA8 + float depth texture
let fogTarget = null;    // target with Fog applied (environment.js)
let shown = null;        // the one of them the canvas, screenshots and tests read
const opaqueScene = new THREE.Scene();
const transparentScene = new THREE.Scene();
const blitMat = new THREE.RawShaderMaterial({ glslVersion: THREE.GLSL3, vertexShader: QUAD_VS, fragmentShader: BLIT_FS,
  uniforms: { src: { value: null } }, depthTest: false, depthWrite: false, blending: THREE.NoBlending });
const blitScene = new THREE.Scene();
const blitQuad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), blitMat);
blitQuad.frustumCulled = false;
blitScene.add(blitQuad);
const orthoCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
const white = new THREE.DataTexture(new Uint8Array([255, 255, 255, 255]), 1, 1);
white.needsUpdate = true;

// ------------------------------------------------------------------ frames
function parseFrame(buf) {
  const magic = new TextDecoder().decode(new Uint8Array(buf, 0, 7));
  if (magic !== 'PYAFXV1') throw new Error('not a pyafx frame');
  const n = new DataView(buf).getUint32(8, true);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 12, n)));
  const base = 12 + n;
  const types = { f32: Float32Array, u8: Uint8Array, i32: Int32Array };
  const resolve = o => {
    if (Array.isArray(o)) return o.map(resolve);
    if (o && typeof o === 'object') {
      if (o.view && o.dtype) {
        const T = types[o.dtype];
        const a = new T(buf, base + o.view[0], o.view[1] / T.BYTES_PER_ELEMENT);
        a.shape = o.shape;
        return a;
      }
      const r = {};
      for (const k in o) r[k] = resolve(o[k]);
      return r;
    }
    return o;
  };
  return resolve(head);
}

async function fetchFrame(t) {
  const q = new URLSearchParams({ t: String(t) });
  const server = {};
  for (const [name, w] of Object.entries(state.overrides)) {
    const m = state.frame && state.frame.morphs.find(e => e.name === name);
    if (m && !m.client) server[name] = w;
  }
  if (Object.keys(server).length) q.set('weights', JSON.stringify(server));
  const res = await fetch(`api/frame?${q}`);
  if (!res.ok) throw new Error(`frame at t=${t}: HTTP ${res.status} ${await res.text()}`);
  return parseFrame(await res.arrayBuffer());
}

function makeTexture(t) {
  // each level is (H, W, 4) uint8: pyafx's own area-averaged mip pyramid (render/texture.py)
  const lv = t.levels.map(l => ({ data: l, width: l.shape[1], height: l.shape[0] }));
  const tex = new THREE.DataTexture(lv[0].data, lv[0].width, lv[0].height);
  tex.mipmaps = lv;
  tex.wrapS = t.repeat_s ? THREE.RepeatWrapping : THREE.ClampToEdgeWrapping;
  tex.wrapT = t.repeat_t ? THREE.RepeatWrapping : THREE.ClampToEdgeWrapping;
  tex.minFilter = THREE.LinearMipmapLinearFilter;
  tex.magFilter = THREE.LinearFilter;
  tex.generateMipmaps = false;
  tex.flipY = false;
  tex.unpackAlignment = 1;
  tex.needsUpdate = true;
  return tex;
}

function clearScenes() {
  for (const s of [opaqueScene, transparentScene]) {
    for (const o of [...s.children]) {
      s.remove(o);
      o.geometry.dispose();
      o.material.dispose();
    }
  }
  if (state.frame) {
    for (const t of state.frame.gpuTextures || []) t.dispose();
    for (const s of state.frame.splatObjects || []) s.geometry.dispose();
  }
}

function buildFrame(f) {
  // typed arrays → three.js objects
  f.gpuTextures = f.textures.map(makeTexture);
  f.meshObjects = f.meshes.map(m => buildMesh(m, f));
  for (const obj of f.meshObjects) (obj.userData.info.transparent ? transparentScene : opaqueScene).add(obj);
  for (const l of f.lines) opaqueScene.add(buildUnlit(l, true));
  for (const p of f.points) opaqueScene.add(buildUnlit(p, false));
  f.splatObjects = f.surfels.map(s => splatter.makeObject(s));
  environment.setFrame(f);
}

function buildUnlit(d, lines) {
  const g = new THREE.BufferGeometry();
  const n = d.positions.length / 3;
  g.setAttribute('position', new THREE.BufferAttribute(d.positions, 3));
  let c = d.colors;
  if (!c) { c = new Float32Array(n * 4); for (let i = 0; i < n; i++) c.set(d.color, 4 * i); }
  g.setAttribute('color', new THREE.BufferAttribute(c, 4));
  const mat = new THREE.RawShaderMaterial({ glslVersion: THREE.GLSL3, vertexShader: UNLIT_VS, fragmentShader: UNLIT_FS,
    blending: THREE.CustomBlending, blendSrc: THREE.OneFactor, blendDst: THREE.OneMinusSrcAlphaFactor,
    blendSrcAlpha: THREE.OneFactor, blendDstAlpha: THREE.OneMinusSrcAlphaFactor });
  const o = lines ? new THREE.LineSegments(g, mat) : new THREE.Points(g, mat);
  o.frustumCulled = false;
  o.userData.info = { transparent: false };
  return o;
}

const eyeUniform = { value: new THREE.Vector3() };

// Each mesh has its own light uniforms: a DirectionalLight lights only its own group
// (render/scene.py lights_for); the server lists the lights reaching each mesh.
function updateLights(f) {
  const L = [];
  if (f.headlight) {
    const d = new THREE.Vector3(0, 0, -1).applyQuaternion(camera.quaternion);
    L.push({ type: 'DirectionalLight', direction: [d.x, d.y, d.z], color: [1, 1, 1], intensity: 1, ambient: 0 });
  }
  for (const o of f.meshObjects) setLights(o.userData.lights, o.userData.info.lights.map(i => f.lights[i]).concat(L));
  // DIBR samples are lit by every light of the scene and the headlight (render/frame.py)
  splatter.setLights(f.lights.concat(L));
}

function buildMesh(m, f) {
  const g = new THREE.BufferGeometry();
  const n = m.positions.length / 3;
  const positions = new Float32Array(m.positions);
  const normals = new Float32Array(m.normals);
  let colors = m.colors ? new Float32Array(m.colors) : new Float32Array(n * 4).fill(1);
  g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  g.setAttribute('normal', new THREE.BufferAttribute(normals, 3));
  g.setAttribute('color', new THREE.BufferAttribute(colors, 4));
  const uvs = m.texcoords.map(t => new Float32Array(t));
  uvs.forEach((t, k) => g.setAttribute(`uv${k}`, new THREE.BufferAttribute(t, 2)));
  const mat = m.material || { diffuse: [1, 1, 1], ambient: 0, specular: [0, 0, 0], emissive: [0, 0, 0], shininess: 0, transparency: 0 };
  const t = m.textures;
  const lights = lightUniforms();
  const uniforms = Object.assign({}, lights, {
    eye: eyeUniform,
    mDiffuse: { value: new THREE.Vector3().fromArray(mat.diffuse) },
    mSpecular: { value: new THREE.Vector3().fromArray(mat.specular) },
    mEmissive: { value: new THREE.Vector3().fromArray(mat.emissive) },
    mAmbient: { value: mat.ambient }, mShininess: { value: mat.shininess }, mTransparency: { value: mat.transparency },
    hasMaterial: { value: !!m.material }, hasColor: { value: !!m.colors }, twoSided: { value: !m.solid },
    alphaMode: { value: { MASK: 1, OPAQUE: 2 }[m.alpha_mode] || 0 }, alphaCutoff: { value: m.alpha_cutoff },
    mtColor: { value: new THREE.Vector3().fromArray(t ? t.color : [1, 1, 1]) }, mtAlpha: { value: t ? t.alpha : 1 },
    mtTransparent: { value: t ? t.transparent : false }, usesSpecular: { value: t ? t.uses_specular : false },
    nComp0: { value: 4 },
  });
  if (t) {
    t.stages.forEach((st, k) => {
      const tex = st.texture === null ? white : f.gpuTextures[st.texture];
      uniforms[`tex${k}`] = { value: tex };
      uniforms[`tt${k}`] = { value: new THREE.Matrix3().fromArray(st.transform) };
      if (k === 0 && st.texture !== null) uniforms.nComp0.value = f.textures[st.texture].n_components;
      // render/multitexture.py run_stages: OFF/OFF skips; a code >= 256 splits RGB and alpha
      const split = v => (v >= 256 ? [v & 255, (v >> 8) - 1] : [v, v]);
      const [rm, am] = split(st.mode), [rs, as] = split(st.source);
      const cv = st.camera_vector, useCam = !!cv && (rm === 19 || am === 19);
      const n = cv ? Math.hypot(...cv) || 1e-30 : 1;
      Object.assign(uniforms, {
        [`mode${k}`]: { value: st.mode }, [`func${k}`]: { value: st.function },
        [`src${k}`]: { value: rs }, [`asrc${k}`]: { value: as },
        [`skip${k}`]: { value: rm === 16 && am === 16 }, [`useCam${k}`]: { value: useCam },
        [`cam${k}`]: { value: new THREE.Vector4(...(cv ? cv.map(x => 0.5 * x / n + 0.5) : [0, 0, 0]), 1) },
      });
    });
  }
  const material = new THREE.RawShaderMaterial({
    glslVersion: THREE.GLSL3, uniforms,
    vertexShader: meshVertexShader(uvs.length), fragmentShader: meshFragmentShader(m, mtGlsl),
    side: m.solid ? THREE.FrontSide : THREE.DoubleSide,
    blending: THREE.CustomBlending, blendSrc: THREE.OneFactor, blendDst: THREE.OneMinusSrcAlphaFactor,
    blendSrcAlpha: THREE.OneFactor, blendDstAlpha: THREE.OneMinusSrcAlphaFactor,
    depthWrite: !m.transparent, depthTest: true,
  });
  const o = new THREE.Mesh(g, material);
  o.frustumCulled = false;
  o.userData.info = m;
  o.userData.lights = lights;
  if (m.morph) o.userData.morph = { base: { positions: m.positions, normals: m.normals, colors: m.colors, texcoords: m.texcoords },
    deltas: m.deltas, attrs: { positions, normals, colors, uvs } };
  return o;
}

// MorphShape on the client: corners = D(0) + Σ w_i (D(e_i) − D(0)) (payload.py)
function applyMorphs() {
  const f = state.frame;
  if (!f) return;
  for (const o of f.meshObjects) {
    const mm = o.userData.morph;
    if (!mm) continue;
    const entry = f.morphs.find(e => e.name === o.userData.info.morph);
    const w = state.overrides[entry.name] || entry.weights;
    const blend = (out, base, key, sub) => {
      if (!base) return;
      out.set(base);
      mm.deltas.forEach((d, i) => {
        const dv = sub === undefined ? d[key] : d[key][sub];
        if (!dv || !w[i]) return;
        for (let j = 0; j < out.length; j++) out[j] += w[i] * dv[j];
      });
    };
    blend(mm.attrs.positions, mm.base.positions, 'positions');
    blend(mm.attrs.normals, mm.base.normals, 'normals');
    if (mm.base.colors) blend(mm.attrs.colors, mm.base.colors, 'colors');
    mm.attrs.uvs.forEach((u, k) => blend(u, mm.base.texcoords[k], 'texcoords', k));
    for (const a of Object.values(o.geometry.attributes)) a.needsUpdate = true;
  }
}

// ---------------------------------------------------------------- cameras
function setCamera(c, keepTarget) {
  camera.position.fromArray(c.position);
  const ax = new THREE.Vector3().fromArray(c.orientation.slice(0, 3));
  const len = ax.length();
  camera.quaternion.setFromAxisAngle(len > 0 ? ax.divideScalar(len) : new THREE.Vector3(0, 0, 1), len > 0 ? c.orientation[3] : 0);
  state.cameraFov = c.fov;
  camera.near = c.near;
  camera.far = c.far;
  camera.updateMatrixWorld();
  if (!keepTarget) {
    const f = state.frame;
    const fwd = new THREE.Vector3(0, 0, -1).applyQuaternion(camera.quaternion);
    let dist = 5;
    if (f && f.bounds) {
      const ctr = new THREE.Vector3().fromArray(f.bounds[0]).add(new THREE.Vector3().fromArray(f.bounds[1])).multiplyScalar(0.5);
      dist = Math.max(ctr.clone().sub(camera.position).dot(fwd), 1e-3);
    }
    controls.target.copy(camera.position).addScaledVector(fwd, dist);
  }
}

function renderSize() {
  if (state.fixedSize) return state.fixedSize;
  const r = canvas.getBoundingClientRect();
  return [Math.max(1, Math.round(r.width)), Math.max(1, Math.round(r.height))];
}

// --------------------------------------------------------------- drawing
function draw() {
  const f = state.frame;
  if (!f) return;
  const [w, h] = renderSize();
  if (canvas.width !== w || canvas.height !== h) renderer.setSize(w, h, !state.fixedSize);
  if (!target || target.width !== w || target.height !== h) {
    if (target) target.dispose();
    target = new THREE.WebGLRenderTarget(w, h, { type: THREE.UnsignedByteType, minFilter: THREE.NearestFilter,
      magFilter: THREE.NearestFilter, generateMipmaps: false, depthBuffer: true,
      depthTexture: new THREE.DepthTexture(w, h, THREE.FloatType) });
    if (fogTarget) fogTarget.dispose();
    fogTarget = new THREE.WebGLRenderTarget(w, h, { type: THREE.UnsignedByteType, minFilter: THREE.NearestFilter,
      magFilter: THREE.NearestFilter, generateMipmaps: false, depthBuffer: false });
  }
  // Viewpoint.fieldOfView spans the shorter side (render/camera.py)
  const fov = state.cameraFov;
  const vfov = w >= h ? fov : 2 * Math.atan(Math.tan(fov / 2) * h / w);
  camera.fov = vfov * 180 / Math.PI;
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld();
  const fpx = 0.5 * Math.min(w, h) / Math.tan(0.5 * fov);
  eyeUniform.value.copy(camera.position);
  updateLights(f);
  const bg = state.background || f.background;
  renderer.setRenderTarget(target);
  renderer.setClearColor(new THREE.Color(bg[0], bg[1], bg[2]), bg[3]);
  renderer.clear(true, true, true);
  if (!state.background) environment.drawBackground(target, camera, fpx);   // the scene's sky / panorama
  renderer.setRenderTarget(target);
  renderer.render(opaqueScene, camera);
  // the EWA rules of pyafx.draw.splat (payload.py SPLAT_PRESETS); 'ewa-legacy': those before issue 14
  splatter.setParams(f.splat_presets[state.quality === 'ewa-legacy' ? 'legacy' : 'default'], f.dibr_lighting);
  const splatQuality = state.quality === 'basic' ? 'basic' : 'ewa';
  for (const s of f.splatObjects) splatter.draw(s, camera, target, fpx, splatQuality, target.depthTexture);
  // transparent meshes back to front by centroid depth (mesh_draw.draw_meshes)
  const view = camera.matrixWorldInverse;
  const depth = o => -new THREE.Vector3().fromArray(o.userData.info.centroid).applyMatrix4(view).z;
  const clear = [...transparentScene.children].sort((a, b) => depth(b) - depth(a));
  clear.forEach((o, i) => { o.renderOrder = i; });
  renderer.setRenderTarget(target);
  renderer.render(transparentScene, camera);
  shown = environment.applyFog(target, fogTarget, camera, fpx) ? fogTarget : target;
  renderer.setRenderTarget(null);
  renderer.setClearColor(0x000000, 0);
  renderer.clear(true, true, true);
  blitMat.uniforms.src.value = shown.texture;
  renderer.render(blitScene, orthoCam);
}

// RGBA8 of the offscreen target, top row first, straight alpha (what a PNG holds).
function readPixels(premultiplied) {
  const [w, h] = [shown.width, shown.height];
  const buf = new Uint8Array(w * h * 4);
  renderer.readRenderTargetPixels(shown, 0, 0, w, h, buf);
  const out = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) out.set(buf.subarray((h - 1 - y) * w * 4, (h - y) * w * 4), y * w * 4);
  if (!premultiplied) {
    for (let i = 0; i < out.length; i += 4) {
      const a = out[i + 3];
      if (a > 0 && a < 255) for (let c = 0; c < 3; c++) out[i + c] = Math.min(255, Math.round(out[i + c] * 255 / a));
    }
  }
  return { width: w, height: h, data: out };
}

function toBase64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

// The screenshot: the offscreen target as a PNG (straight alpha), what the tests compare.
function screenshotDataURL() {
  draw();
  const { width, height, data } = readPixels(false);
  const c = document.createElement('canvas');
  c.width = width; c.height = height;
  c.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(data.buffer), width, height), 0, 0);
  return c.toDataURL('image/png');
}

function screenshot() {
  const a = document.createElement('a');
  a.download = `pyafx-view-t${state.time.toFixed(2)}.png`;
  a.href = screenshotDataURL();
  a.click();
}

// ------------------------------------------------------------------ time
async function loadTime(t) {
  const pre = state.prefetched;
  state.prefetched = null;
  const f = await (pre && pre.t === t ? pre.frame : fetchFrame(t));
  const first = !state.frame;
  clearScenes();
  state.frame = f;
  state.time = t;
  buildFrame(f);
  applyMorphs();
  if (first) {
    setCamera(f.camera);
    fillPanel(f);
  } else {
    updateMorphPanel(f);
  }
  document.getElementById('time').value = String(t);
  document.getElementById('time-label').textContent = `${t.toFixed(2)} s`;
  draw();
  return f;
}

function setTime(t) {
  const run = async () => {
    try { await loadTime(t); } catch (e) { errors.push(String(e)); status(String(e)); throw e; }
  };
  state.loading = (state.loading || Promise.resolve()).then(run, run);
  return state.loading;
}

let playStart = 0, playFrom = 0, inflight = false;
function tick(now) {
  if (state.playing && state.frame) {
    const dur = state.frame.duration_s || 1;
    const t = (playFrom + (now - playStart) / 1000) % dur;
    if (!inflight && state.frame.animated) {
      inflight = true;
      setTime(t).finally(() => { inflight = false; });
    }
  }
  requestAnimationFrame(tick);
}

// ------------------------------------------------------------------ panel
function status(msg) { document.getElementById('status').textContent = msg; }

function fillPanel(f) {
  const time = document.getElementById('time');
  time.max = String(f.duration_s);
  time.step = 'any';
  time.addEventListener('input', () => setTime(parseFloat(time.value)));
  document.getElementById('play').addEventListener('click', () => {
    state.playing = !state.playing;
    playStart = performance.now();
    playFrom = state.time;
    document.getElementById('play').innerHTML = state.playing ? '&#10074;&#10074;' : '&#9654;';
  });
  const q = document.getElementById('quality');
  q.value = state.quality;
  q.addEventListener('change', () => { state.quality = q.value; draw(); });
  const vps = document.getElementById('viewpoints');
  vps.innerHTML = '<option value="-1">(default view)</option>' +
    f.viewpoints.map((v, i) => `<option value="${i}">${escapeHtml(v.name)}</option>`).join('');
  vps.addEventListener('change', () => {
    const i = parseInt(vps.value, 10);
    setCamera(i < 0 ? state.frame.camera : state.frame.viewpoints[i]);
    draw();
  });
  document.getElementById('screenshot').addEventListener('click', screenshot);
  updateMorphPanel(f);
  fetch('api/info').then(r => r.json()).then(showInfo).catch(e => status(String(e)));
}

function updateMorphPanel(f) {
  const box = document.getElementById('morphs');
  const sig = f.morphs.map(m => `${m.name}:${m.n_targets}`).join(',');
  if (box.dataset.sig !== sig) {
    box.dataset.sig = sig;
    box.innerHTML = f.morphs.length ? '<h2>MorphShape weights</h2>' : '';
    for (const m of f.morphs) {
      const div = document.createElement('div');
      div.className = 'morph';
      div.innerHTML = `<b>${escapeHtml(m.name)}</b>` + m.weights.map((w, i) =>
        `<label>target ${i} <input type="range" min="0" max="1" step="0.01" data-morph="${escapeHtml(m.name)}" data-i="${i}">
         <span></span></label>`).join('');
      box.appendChild(div);
    }
    box.querySelectorAll('input').forEach(inp => inp.addEventListener('input', () => {
      setWeight(inp.dataset.morph, parseInt(inp.dataset.i, 10), parseFloat(inp.value));
    }));
  }
  box.querySelectorAll('input').forEach(inp => {
    const m = f.morphs.find(e => e.name === inp.dataset.morph);
    const w = (state.overrides[m.name] || m.weights)[parseInt(inp.dataset.i, 10)];
    inp.value = String(w);
    inp.nextElementSibling.textContent = w.toFixed(2);
  });
}

function setWeight(name, i, w) {
  const m = state.frame.morphs.find(e => e.name === name);
  if (!m) throw new Error(`no MorphShape ${name}`);
  const cur = (state.overrides[name] || m.weights).slice();
  cur[i] = w;
  state.overrides[name] = cur;
  if (m.client) {
    applyMorphs();
    updateMorphPanel(state.frame);
    draw();
    return Promise.resolve();
  }
  return setTime(state.time);        // the server blends this one
}

function escapeHtml(s) {
  return String(s).replace(/[&<>"']/g, c => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
}

function showInfo(info) {
  // pyafx info's summary (commands/summary.py): node counts, the AFX nodes, warnings
  const lines = [];
  if (info.error) lines.push(info.error);
  if (info.format) lines.push(`format: ${info.format}, ${info.total_nodes} nodes`);
  if (info.nodes) lines.push(Object.entries(info.nodes).map(([k, v]) => `${k} ${v}`).join(', '));
  if (info.defs && info.defs.length) lines.push(`DEF: ${info.defs.join(', ')}`);
  if (info.routes) lines.push(`ROUTEs: ${info.routes}`);
  if (info.commands) lines.push(`timed commands: ${info.commands}`);
  if (info.afx && info.afx.length) {
    lines.push('', 'AFX nodes:');
    for (const n of info.afx) {
      const { type, def, ...rest } = n;
      lines.push(`${type}${def ? ' ' + def : ''}: ` +
        Object.entries(rest).map(([k, v]) => `${k} ${typeof v === 'object' ? JSON.stringify(v) : v}`).join(', '));
    }
  }
  const body = document.getElementById('info-body');
  body.textContent = lines.join('\n');
  for (const w of info.warnings || []) {
    const d = document.createElement('div');
    d.className = 'warn';
    d.textContent = `warning: ${w}`;
    body.appendChild(d);
  }
}

// ------------------------------------------------------------------ start
controls.addEventListener('change', draw);
window.addEventListener('resize', draw);

async function start() {
  const t0 = performance.now();
  // the first frame is requested at once, beside the combiner's source (both are needed)
  const glsl = fetch('api/multitexture.glsl').then(r => r.text());
  state.prefetched = { t: state.time, frame: fetchFrame(state.time) };
  state.prefetched.frame.catch(() => {});     // (reported by loadTime)
  mtGlsl = await glsl;
  await setTime(state.time);
  state.firstFrameAt = performance.now();
  state.firstFrameMs = state.firstFrameAt - t0;
  requestAnimationFrame(tick);
}

// The hook tests and tools drive the viewer through (tests/view/).
window.pyafx = {
  errors,
  get firstFrameMs() { return state.firstFrameMs; },
  get firstFrameAt() { return state.firstFrameAt; },     // performance.now() of the first frame drawn
  get frame() { return state.frame; },
  setSize(w, h) { state.fixedSize = [w, h]; draw(); },
  setCamera(c) { setCamera(c); draw(); },
  setQuality(q) { state.quality = q; draw(); },
  setBackground(bg) { state.background = bg; draw(); },
  setTime,
  setWeight,
  idle() { return state.loading || Promise.resolve(); },
  screenshotDataURL,
  setCameraRaw(c) { setCamera(c, true); draw(); },
  getCamera() {    // the current view as pyafx's Camera fields (VRML axis-angle orientation)
    const q = camera.quaternion.clone().normalize();
    const angle = 2 * Math.acos(Math.min(1, Math.abs(q.w)));
    const s = Math.sqrt(Math.max(1 - q.w * q.w, 0)) * Math.sign(q.w || 1);
    const axis = s > 1e-9 ? [q.x / s, q.y / s, q.z / s] : [0, 0, 1];
    return { position: camera.position.toArray(), orientation: [...axis, s > 1e-9 ? angle : 0],
      fov: state.cameraFov, near: camera.near, far: camera.far };
  },
  draw,
  timeDraw(n) { const gl = renderer.getContext(); const px = new Uint8Array(4); draw(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const t = performance.now(); for (let i = 0; i < n; i++) { draw(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); }
    return (performance.now() - t) / n; },
  pixels(premultiplied) { draw(); const p = readPixels(!!premultiplied); return { width: p.width, height: p.height, b64: toBase64(p.data) }; },
};
window.pyafx.ready = start().catch(e => { errors.push(String(e)); status(String(e)); throw e; });
