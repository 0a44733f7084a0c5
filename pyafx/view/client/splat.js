// EWA surface splatting on the GPU (Botsch, Hornung, Zwicker & Kobbelt 2005), with the
// kernel, low-pass filter, depth tolerance and passes of pyafx/render/splat.py:
//   pass 1 (visibility): nearest depth of kernel cores and of any fragment, MAX-blended
//          as q = 1/(1+z) into an RG32F target (cleared to 0 = infinitely far);
//   pass 2 (accumulation): fragments within the depth tolerance of that surface add
//          w·rgba and (w, w·Δz, w_core) into two RGBA32F targets (additive blending);
//   pass 3 (normalisation): divide by w, composite "over" the scene, write the depth.
// Basic mode draws opaque screen-aligned discs at the centre depth with the z-buffer.
import * as THREE from 'three';

const SETUP = `
precision highp float;
precision highp int;
in vec3 position;     // the surfel centre (one point sprite per surfel)
in vec4 iCol;
in vec3 iU;
in vec3 iV;
in vec3 iN;
uniform mat4 viewM;
uniform float fpx, W, H, near, far, lowpass, sigmaRel, depthTol;
uniform bool twoSided, hasNrm, basic;
flat out vec4 c0;   // mx, my, tc, amp (signed)
flat out vec4 c1;   // nx, ny, den0, tol
flat out vec4 c2;   // udx, udy, ca, zlo
flat out vec4 c3;   // vdx, vdy, cb, zhi
flat out vec4 c4;   // m00, m01, m11, r2px (basic)
flat out vec4 col;

void cull() { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); }

void main() {
  col = iCol;
  vec3 p = (viewM * vec4(position, 1.0)).xyz;
  vec3 u = mat3(viewM) * iU;
  vec3 v = mat3(viewM) * iV;
  vec3 n = cross(u, v);
  float lu2 = dot(u, u), lv2 = dot(v, v), n2 = dot(n, n);
  if (!(lu2 > 0.0 && lv2 > 0.0 && n2 > 1e-12 * lu2 * lv2)) { cull(); return; }
  float tc = -p.z;
  if (!(tc >= near && tc <= far)) { cull(); return; }
  vec3 e = -p;
  vec3 fn = hasNrm ? mat3(viewM) * iN : n;
  float facing = dot(fn, e);
  if (!twoSided && !(facing > 0.0)) { cull(); return; }
  float cosView = abs(dot(n, e)) / (sqrt(n2) * length(e));
  if (cosView < 1e-9) { cull(); return; }
  float radius = sqrt(max(lu2, lv2));
  float cx = 0.5 * W, cy = 0.5 * H;
  float inv = 1.0 / tc;
  float mx = cx + fpx * p.x * inv;
  float my = cy - fpx * p.y * inv;
  float scale = tc / fpx;
  float j00 = fpx * inv * (u.x + p.x * u.z * inv);
  float j01 = fpx * inv * (v.x + p.x * v.z * inv);
  float j10 = -fpx * inv * (u.y + p.y * u.z * inv);
  float j11 = -fpx * inv * (v.y + p.y * v.z * inv);
  float rpx = fpx * radius * inv;
  float sgn = facing >= 0.0 ? 1.0 : -1.0;
  float bx0, bx1, by0, by1;
  c0 = vec4(mx, my, tc, sgn);
  if (basic) {
    c4 = vec4(0.0, 0.0, 0.0, rpx * rpx);
    bx0 = min(mx - rpx, floor(mx) + 0.5); bx1 = max(mx + rpx, floor(mx) + 0.5);
    by0 = min(my - rpx, floor(my) + 0.5); by1 = max(my + rpx, floor(my) + 0.5);
  } else {
    float sig2 = sigmaRel * sigmaRel, cut2 = 1.0 / sig2;
    float k00 = sig2 * (j00 * j00 + j01 * j01);
    float k01 = sig2 * (j00 * j10 + j01 * j11);
    float k11 = sig2 * (j10 * j10 + j11 * j11);
    float s00 = k00 + lowpass, s01 = k01, s11 = k11 + lowpass;
    float detS = s00 * s11 - s01 * s01;
    if (!(detS > 0.0)) { cull(); return; }
    float i00 = s11 / detS, i01 = -s01 / detS, i11 = s00 / detS;
    c4.x = j00 * (i00 * j00 + i01 * j10) + j10 * (i01 * j00 + i11 * j10);
    c4.y = j00 * (i00 * j01 + i01 * j11) + j10 * (i01 * j01 + i11 * j11);
    c4.z = j01 * (i00 * j01 + i01 * j11) + j11 * (i01 * j01 + i11 * j11);
    c4.w = 0.0;
    c0.w = sgn * sig2 * abs(j00 * j11 - j01 * j10) / sqrt(detS);
    float invn2 = 1.0 / n2;
    vec3 ud = cross(v, n) * invn2;
    vec3 vd = cross(n, u) * invn2;
    c1 = vec4(n.x * scale, -n.y * scale, dot(p, n), depthTol * radius / max(cosView, 0.25));
    float ext = sqrt(u.z * u.z + v.z * v.z);
    c2 = vec4(ud.x * scale, -ud.y * scale, dot(p, ud), tc - ext);
    c3 = vec4(vd.x * scale, -vd.y * scale, dot(p, vd), tc + ext);
    float hx = sqrt(cut2 * s00), hy = sqrt(cut2 * s11);
    bx0 = mx - hx; bx1 = mx + hx; by0 = my - hy; by1 = my + hy;
    for (int k = 0; k < 4; k++) {
      float su = (k & 1) != 0 ? 1.0 : -1.0;
      float sv = (k & 2) != 0 ? 1.0 : -1.0;
      vec3 q = p + su * u + sv * v;
      float qd = -q.z;
      if (qd < near) { bx0 = -1.0; bx1 = W + 1.0; by0 = -1.0; by1 = H + 1.0; break; }
      float qx = cx + fpx * q.x / qd, qy = cy - fpx * q.y / qd;
      bx0 = min(bx0, qx); bx1 = max(bx1, qx); by0 = min(by0, qy); by1 = max(by1, qy);
    }
  }
  bx0 = max(bx0, -1.0); by0 = max(by0, -1.0); bx1 = min(bx1, W + 1.0); by1 = min(by1, H + 1.0);
  float x0 = max(ceil(bx0 - 0.5), 0.0), x1 = min(floor(bx1 - 0.5), W - 1.0);
  float y0 = max(ceil(by0 - 0.5), 0.0), y1 = min(floor(by1 - 0.5), H - 1.0);
  if (x0 > x1 || y0 > y1) { cull(); return; }
  // a square sprite over the pixel box [x0, x1+1] x [y0, y1+1] (its extra pixels fail
  // the kernel's cutoff test): the setup above runs once per surfel, not per corner
  float size = max(x1 + 1.0 - x0, y1 + 1.0 - y0);
  float X = x0 + 0.5 * size, Y = y0 + 0.5 * size;
  gl_PointSize = size;
  gl_Position = vec4(2.0 * X / W - 1.0, 1.0 - 2.0 * Y / H, 0.0, 1.0);
}
`;

// The per-pixel part shared by passes 1 and 2: ray/tangent-plane solve relative to the
// centre's ray, the pulled-back filter's r², the depth (render/splat.py _ewa_kernel).
const FRAGMENT_COMMON = `
precision highp float;
precision highp int;
flat in vec4 c0;
flat in vec4 c1;
flat in vec4 c2;
flat in vec4 c3;
flat in vec4 c4;
flat in vec4 col;
uniform float H, near, far, sigmaRel;
uniform sampler2D priorDepth;     // the scene's depth buffer (meshes, earlier objects)
uniform sampler2D vis;            // pass 1 result

float linearDepth(float d) {      // GL window depth -> camera distance (inf: nothing)
  if (d >= 1.0) return 1e30;
  return far * near / (far - d * (far - near));
}

bool fragmentAt(out float r2, out float z, out bool core) {
  float dx = gl_FragCoord.x - c0.x;
  float dy = (H - gl_FragCoord.y) - c0.y;
  float ua = dy * c2.y + dx * c2.x;
  float vb = dy * c3.y + dx * c3.x;
  float dn = dy * c1.y + dx * c1.x;
  float den = c1.z + dn;
  if (abs(den) <= 1e-12 * abs(c1.z)) return false;
  float s = dn / den;
  float a = ua - s * (ua + c2.z);
  float b = vb - s * (vb + c3.z);
  r2 = c4.x * a * a + 2.0 * c4.y * a * b + c4.z * b * b;
  if (r2 > 1.0 / (sigmaRel * sigmaRel)) return false;
  z = c0.z - s * c0.z;
  if (z < near) return false;
  z = clamp(z, c2.w, c3.w);
  core = a * a + b * b <= 1.0;
  return true;
}

// The front surface of pass 1 at this pixel, and what was drawn before.
void front(out float zf, out float zprior) {
  ivec2 ij = ivec2(gl_FragCoord.xy);
  zprior = linearDepth(texelFetch(priorDepth, ij, 0).r);
  vec2 q = texelFetch(vis, ij, 0).rg;
  float zfront = q.x > 0.0 ? 1.0 / q.x - 1.0 : 1e30;
  float zany = q.y > 0.0 ? 1.0 / q.y - 1.0 : 1e30;
  zf = zfront < zprior ? zfront : zany;
}
`;

const VIS_FS = FRAGMENT_COMMON + `
out vec4 outColor;
void main() {
  float r2, z; bool core;
  if (!fragmentAt(r2, z, core)) discard;
  outColor = vec4(core ? 1.0 / (1.0 + z) : 0.0, 1.0 / (1.0 + z), 0.0, 0.0);
}
`;

const ACC_FS = FRAGMENT_COMMON + `
layout(location = 0) out vec4 acc0;
layout(location = 1) out vec4 acc1;
void main() {
  float r2, z; bool core;
  if (!fragmentAt(r2, z, core)) discard;
  float zf, zprior;
  front(zf, zprior);
  if (!(z <= zf + c1.w && z < zprior)) discard;
  float w = abs(c0.w) * exp(-0.5 * r2);
  acc0 = w * col;
  acc1 = vec4(w, core ? w * (z - zf) : 0.0, core ? w : 0.0, w * zf);   // zf: for pass 3
}
`;

const RESOLVE_FS = `
precision highp float;
precision highp int;
uniform sampler2D acc0, acc1;
uniform float near, far;
out vec4 outColor;
void main() {
  // (the scene's depth texture is the target here: zf comes from pass 2 instead)
  ivec2 ij = ivec2(gl_FragCoord.xy);
  vec4 a0 = texelFetch(acc0, ij, 0);
  vec4 a1 = texelFetch(acc1, ij, 0);
  float w = a1.x;
  if (!(w > 0.0)) discard;
  float a = a0.a / w;
  outColor = vec4(a0.rgb / w * a, a);
  float zf = a1.w / w;
  float z = zf + (a1.z > 0.0 ? a1.y / a1.z : 0.0);
  gl_FragDepth = clamp(far * (1.0 - near / z) / (far - near), 0.0, 1.0);
}
`;

const BASIC_FS = `
precision highp float;
precision highp int;
flat in vec4 c0;
flat in vec4 c1;
flat in vec4 c2;
flat in vec4 c3;
flat in vec4 c4;
flat in vec4 col;
uniform float H, near, far;
out vec4 outColor;
void main() {
  vec2 pix = vec2(gl_FragCoord.x, H - gl_FragCoord.y);
  vec2 d = pix - c0.xy;
  bool centre = floor(pix) == floor(c0.xy);
  if (!(dot(d, d) <= c4.w || centre)) discard;
  float tc = c0.z;
  gl_FragDepth = clamp(far * (1.0 - near / tc) / (far - near), 0.0, 1.0);
  outColor = vec4(col.rgb * col.a, col.a);
}
`;

const QUAD_VS = `precision highp float;
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }
`;

export class Splatter {
  constructor(renderer) {
    this.renderer = renderer;
    const gl = renderer.getContext();
    this.floatBlend = !!gl.getExtension('EXT_float_blend');
    gl.getExtension('EXT_color_buffer_float');
    this.size = [0, 0];
    this.uniforms = {
      viewM: { value: new THREE.Matrix4() }, fpx: { value: 1 }, W: { value: 1 }, H: { value: 1 },
      near: { value: 0.1 }, far: { value: 100 }, lowpass: { value: 1.0 }, sigmaRel: { value: 0.5 },
      depthTol: { value: 1.0 }, twoSided: { value: false }, hasNrm: { value: false }, basic: { value: false },
      priorDepth: { value: null }, vis: { value: null },
    };
    const mk = (fs, extra) => new THREE.RawShaderMaterial(Object.assign({
      glslVersion: THREE.GLSL3, vertexShader: SETUP, fragmentShader: fs, uniforms: this.uniforms,
      depthTest: false, depthWrite: false, blending: THREE.CustomBlending,
      blendEquation: THREE.AddEquation, blendSrc: THREE.OneFactor, blendDst: THREE.OneFactor,
      side: THREE.DoubleSide,
    }, extra));
    this.visMat = mk(VIS_FS, { blendEquation: THREE.MaxEquation, blendEquationAlpha: THREE.MaxEquation });
    this.accMat = mk(ACC_FS, {});
    this.basicMat = mk(BASIC_FS, { blending: THREE.CustomBlending, blendSrc: THREE.OneFactor,
      blendDst: THREE.ZeroFactor, depthTest: true, depthWrite: true });
    this.resolveUniforms = { acc0: { value: null }, acc1: { value: null },
      near: this.uniforms.near, far: this.uniforms.far };
    this.resolveMat = new THREE.RawShaderMaterial({
      glslVersion: THREE.GLSL3, vertexShader: QUAD_VS, fragmentShader: RESOLVE_FS,
      uniforms: this.resolveUniforms, depthTest: true, depthFunc: THREE.AlwaysDepth, depthWrite: true,
      blending: THREE.CustomBlending, blendEquation: THREE.AddEquation, blendSrc: THREE.OneFactor,
      blendDst: THREE.OneMinusSrcAlphaFactor, blendSrcAlpha: THREE.OneFactor,
      blendDstAlpha: THREE.OneMinusSrcAlphaFactor,
    });
    this.quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), this.resolveMat);
    this.quad.frustumCulled = false;
    this.quadScene = new THREE.Scene();
    this.quadScene.add(this.quad);
    this.orthoCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.objScene = new THREE.Scene();
  }

  setSize(w, h) {
    if (this.size[0] === w && this.size[1] === h) return;
    this.size = [w, h];
    if (this.visTarget) { this.visTarget.dispose(); this.accTarget.dispose(); }
    const opts = { type: THREE.FloatType, minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
      depthBuffer: false, generateMipmaps: false };
    this.visTarget = new THREE.WebGLRenderTarget(w, h, Object.assign({ format: THREE.RGFormat }, opts));
    this.accTarget = new THREE.WebGLMultipleRenderTargets(w, h, 2, opts);
  }

  // A Surfels object from the frame → one point sprite per surfel.
  makeObject(s) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(s.positions, 3));
    g.setAttribute('iCol', new THREE.BufferAttribute(s.colors, 4));
    g.setAttribute('iU', new THREE.BufferAttribute(s.axis_u, 3));
    g.setAttribute('iV', new THREE.BufferAttribute(s.axis_v, 3));
    g.setAttribute('iN', new THREE.BufferAttribute(s.normals || new Float32Array(s.count * 3), 3));
    const mesh = new THREE.Points(g, this.accMat);
    mesh.frustumCulled = false;
    mesh.userData.hasNrm = !!s.normals;
    return mesh;
  }

  // Splat one object into `target` (colour + depth texture) seen by `camera`.
  draw(obj, camera, target, fpx, quality, sceneDepth) {
    const r = this.renderer, u = this.uniforms;
    const [w, h] = [target.width, target.height];
    this.setSize(w, h);
    u.viewM.value.copy(camera.matrixWorldInverse);
    u.fpx.value = fpx; u.W.value = w; u.H.value = h;
    u.near.value = camera.near; u.far.value = camera.far;
    u.hasNrm.value = obj.userData.hasNrm;
    u.basic.value = quality === 'basic';
    this.objScene.add(obj);
    if (quality === 'basic') {
      obj.material = this.basicMat;
      r.setRenderTarget(target);
      r.render(this.objScene, camera);
    } else {
      u.priorDepth.value = sceneDepth;
      obj.material = this.visMat;
      r.setRenderTarget(this.visTarget);
      r.setClearColor(0x000000, 0);
      r.clear(true, false, false);
      r.render(this.objScene, camera);
      u.vis.value = this.visTarget.texture;
      obj.material = this.accMat;
      r.setRenderTarget(this.accTarget);
      r.clear(true, false, false);
      r.render(this.objScene, camera);
      const ru = this.resolveUniforms;
      ru.acc0.value = this.accTarget.texture[0];
      ru.acc1.value = this.accTarget.texture[1];
      r.setRenderTarget(target);
      r.render(this.quadScene, this.orthoCam);
    }
    this.objScene.remove(obj);
  }
}
