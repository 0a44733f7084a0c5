// EWA surface splatting on the GPU (Botsch, Hornung, Zwicker & Kobbelt 2005), with the
// kernel, low-pass filter, view-quality weighting, coverage alpha, depth tolerance and
// passes of pyafx/draw/splat.py. Its constants arrive with the frame (`frame.splat`,
// from pyafx/view/payload.py SPLAT_PRESETS, which reads render/splat.py):
//   pass 1 (visibility): nearest depth of kernel cores and of any fragment, MAX-blended
//          as q = 1/(1+z) into an RG32F target (cleared to 0 = infinitely far);
//   pass 2 (accumulation): fragments within the depth tolerance of that surface add
//          the view-weighted w·q·rgba, (w·q, w·q·Δz, w·q_core, w·q·z_front) and the plain
//          kernel weight w (coverage) into three float targets (additive blending);
//   pass 3 (normalisation): divide by w·q, alpha × coverage (the edge rule), composite
//          "over" the scene, write the mean core depth.
// Basic mode draws opaque screen-aligned discs at the centre depth with the z-buffer.
import * as THREE from 'three';
import { LIGHTING, lightUniforms, setLights } from './shaders.js';

// The per-surfel coefficients the setup hands to the fragment passes (one table: the
// vertex shader's outputs and the fragment shaders' inputs are generated from it).
const VARYINGS = [
  ['c0', 'mx, my, tc, amp (signed)'],
  ['c1', 'nx, ny, den0, tol'],
  ['c2', 'udx, udy, ca, zlo'],
  ['c3', 'vdx, vdy, cb, zhi'],
  ['c4', 'm00, m01, m11, view weight q^p (EWA) | r2px (basic)'],
  ['col', 'rgba'],
  ['nrm', 'world normal × facing sign (deferred shading)'],
];
const varyings = dir => VARYINGS.map(([n, what]) => `flat ${dir} vec4 ${n};   // ${what}`).join('\n') + '\n';
const HEAD = 'precision highp float;\nprecision highp int;\n';

const SETUP = HEAD + `
in vec3 position;     // the surfel centre (one point sprite per surfel)
in vec4 iCol;
in vec3 iU;
in vec3 iV;
in vec3 iN;
uniform mat4 viewM;
uniform float fpx, W, H, near, far, lowpass, sigmaRel, depthTol, viewPower;
uniform bool twoSided, hasNrm, basic, lowpassMax;
` + varyings('out') + `
void cull() { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); }

// render/splat.py _max_with_isotropic: eigenvectors of K, eigenvalues max(e_i, lam)
vec3 maxWithIsotropic(float k00, float k01, float k11, float lam) {
  float m = 0.5 * (k00 + k11);
  float d = sqrt(0.25 * (k00 - k11) * (k00 - k11) + k01 * k01);
  float e2 = m - d;
  float big = max(m + d, lam), small = max(e2, lam);
  if (!(d > 0.0)) return vec3(small, 0.0, small);
  float g = (big - small) / (2.0 * d);
  return vec3(small + g * (k00 - e2), g * k01, small + g * (k11 - e2));
}

void main() {
  col = iCol;
  nrm = vec4(0.0);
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
  nrm = vec4(sgn * iN, 0.0);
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
    vec3 s = lowpassMax ? maxWithIsotropic(k00, k01, k11, lowpass) : vec3(k00 + lowpass, k01, k11 + lowpass);
    float s00 = s.x, s01 = s.y, s11 = s.z;
    float detS = s00 * s11 - s01 * s01;
    if (!(detS > 0.0)) { cull(); return; }
    float i00 = s11 / detS, i01 = -s01 / detS, i11 = s00 / detS;
    c4.x = j00 * (i00 * j00 + i01 * j10) + j10 * (i01 * j00 + i11 * j10);
    c4.y = j00 * (i00 * j01 + i01 * j11) + j10 * (i01 * j01 + i11 * j11);
    c4.z = j01 * (i00 * j01 + i01 * j11) + j11 * (i01 * j01 + i11 * j11);
    // view quality q = smaller / larger singular value of [u v] (Gram eigenvalues)
    float uv = dot(u, v), gm = 0.5 * (lu2 + lv2);
    float gd = sqrt(0.25 * (lu2 - lv2) * (lu2 - lv2) + uv * uv);
    c4.w = viewPower > 0.0 ? pow(max(gm - gd, 0.0) / (gm + gd), 0.5 * viewPower) : 1.0;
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
const FRAGMENT_COMMON = HEAD + varyings('in') + `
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

// A fragment of pass 2: inside the cutoff, within the depth tolerance of the front
// surface and in front of what was drawn before.
bool accepted(out float r2, out float z, out bool core, out float zf) {
  if (!fragmentAt(r2, z, core)) return false;
  float zprior;
  front(zf, zprior);
  return z <= zf + c1.w && z < zprior;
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
layout(location = 2) out vec4 acc2;
void main() {
  float r2, z, zf; bool core;
  if (!accepted(r2, z, core, zf)) discard;
  float w = abs(c0.w) * exp(-0.5 * r2);
  float wq = w * c4.w;                 // view-quality weighted (render/splat.py _ACC_W)
  acc0 = wq * col;
  acc1 = vec4(wq, core ? wq * (z - zf) : 0.0, core ? wq : 0.0, wq * zf);   // zf: for pass 3
  acc2 = vec4(w, wq * nrm.xyz);        // coverage: the plain kernel weight (_ACC_COV); normal (_ACC_NRM)
}
`;

// Pass 2b, only for the solid-core coverage rule: the accepted fragments' largest
// cut² − r² (render/splat.py _ACC_GEO), MAX-blended (the accumulation targets add).
const GEO_FS = FRAGMENT_COMMON + `
out vec4 outColor;
void main() {
  float r2, z, zf; bool core;
  if (!accepted(r2, z, core, zf)) discard;
  outColor = vec4(1.0 / (sigmaRel * sigmaRel) - r2, 0.0, 0.0, 0.0);
}
`;

// Deferred lighting of the samples (render/splat.py _shade_in_place with
// shading.shade_points): the pixel's point at view depth z, the normalised normal,
// two-sided VRML97 light with POINT_MATERIAL and the sample colour as diffuse colour.
const SHADE = LIGHTING + `
uniform float W, fpx;
uniform bool lit;
uniform mat3 camRot;                   // camera → world
uniform vec3 eye;
vec3 shadeSample(vec3 rgb, vec3 n, float z) {
  if (!lit) return rgb;
  vec2 px = vec2(gl_FragCoord.x, H - gl_FragCoord.y);
  vec3 P = eye + camRot * (vec3((px.x - 0.5 * W) / fpx, -(px.y - 0.5 * H) / fpx, -1.0) * z);
  vec3 N = normalize(n / max(length(n), 1e-30));
  vec3 V = normalize(eye - P);
  if (dot(N, V) < 0.0) N = -N;
  vec3 diff, spec;
  lightVRML(P, N, V, rgb, diff, spec);
  return clamp(diff + spec, 0.0, 1.0);
}
`;

const RESOLVE_FS = HEAD + `
uniform sampler2D acc0, acc1, acc2, geo;
uniform float near, far, H, edgeW0, edgeSlope, sigmaRel, solidRho, mag0, mag1;
uniform bool edgeAlpha;
` + SHADE + `
out vec4 outColor;

// Distance to the nearest accepted splat centre in kernel units (1: none reaches).
float coreDistance(ivec2 ij) {
  ivec2 n = textureSize(geo, 0) - 1;
  float g = texelFetch(geo, clamp(ij, ivec2(0), n), 0).x;
  return sqrt(max(1.0 - sigmaRel * sigmaRel * g, 0.0));
}

// render/splat.py _edge_coverage: the weight rule, steepened and joined by the solid
// cores where splats are magnified (solidRho 0: the weight rule alone).
float edgeCoverage(float cov, ivec2 ij) {
  float c = cov / edgeW0;
  if (c >= 0.5 + 0.5 / edgeSlope) return 1.0;
  float lo = 1.0, hi = edgeSlope, t = 0.0, mag = 1.0, d = 1.0;
  if (solidRho > 0.0 && c > 0.0) {
    d = coreDistance(ij);
    float gx = max(abs(coreDistance(ij + ivec2(1, 0)) - d), abs(d - coreDistance(ij - ivec2(1, 0))));
    float gy = max(abs(coreDistance(ij + ivec2(0, 1)) - d), abs(d - coreDistance(ij - ivec2(0, 1))));
    float g = sqrt(gx * gx + gy * gy);
    if (g > 0.0) {
      mag = 1.0 / g;
      t = clamp((mag - mag0) / (mag1 - mag0), 0.0, 1.0);
      lo = max(lo, t * mag);
      hi = max(hi, t * mag);
    }
  }
  c = c > 0.5 ? 0.5 + hi * (c - 0.5) : 0.5 - lo * (0.5 - c);
  c = clamp(c, 0.0, 1.0);
  if (t > 0.0) c = max(c, clamp(0.5 + (t * solidRho - d) * mag, 0.0, 1.0));
  return c;
}

void main() {
  // (the scene's depth texture is the target here: zf comes from pass 2 instead)
  ivec2 ij = ivec2(gl_FragCoord.xy);
  vec4 a0 = texelFetch(acc0, ij, 0);
  vec4 a1 = texelFetch(acc1, ij, 0);
  vec4 a2 = texelFetch(acc2, ij, 0);
  float w = a1.x;
  if (!(w > 0.0)) discard;
  float a = a0.a / w;
  float zf = a1.w / w;
  vec3 rgb = shadeSample(a0.rgb / w, a2.yzw, zf);     // lit at the front surface (z_front)
  if (edgeAlpha) a *= edgeCoverage(a2.x, ij);     // render/splat.py _resolve_kernel
  outColor = vec4(rgb * a, a);
  float z = zf + (a1.z > 0.0 ? a1.y / a1.z : 0.0);
  gl_FragDepth = clamp(far * (1.0 - near / z) / (far - near), 0.0, 1.0);
}
`;

const BASIC_FS = HEAD + varyings('in') + `
uniform float H, near, far;
` + SHADE + `
out vec4 outColor;
void main() {
  vec2 pix = vec2(gl_FragCoord.x, H - gl_FragCoord.y);
  vec2 d = pix - c0.xy;
  bool centre = floor(pix) == floor(c0.xy);
  if (!(dot(d, d) <= c4.w || centre)) discard;
  float tc = c0.z;
  gl_FragDepth = clamp(far * (1.0 - near / tc) / (far - near), 0.0, 1.0);
  outColor = vec4(shadeSample(col.rgb, nrm.xyz, tc) * col.a, col.a);   // lit at the centre depth
}
`;

const QUAD_VS = HEAD + `
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }
`;

const ADD = { blending: THREE.CustomBlending, blendEquation: THREE.AddEquation,
  blendSrc: THREE.OneFactor, blendDst: THREE.OneFactor };
const MAX = { blending: THREE.CustomBlending, blendEquation: THREE.MaxEquation, blendEquationAlpha: THREE.MaxEquation,
  blendSrc: THREE.OneFactor, blendDst: THREE.OneFactor };
const OVER = { blending: THREE.CustomBlending, blendEquation: THREE.AddEquation, blendSrc: THREE.OneFactor,
  blendDst: THREE.OneMinusSrcAlphaFactor, blendSrcAlpha: THREE.OneFactor, blendDstAlpha: THREE.OneMinusSrcAlphaFactor };

// The passes as data: name → shaders, blending, depth use, and the target each draws into.
const PASSES = {
  vis: { fs: VIS_FS, blend: MAX, target: 'vis', clear: true },
  acc: { fs: ACC_FS, blend: ADD, target: 'acc', clear: true },
  geo: { fs: GEO_FS, blend: MAX, target: 'geo', clear: true },
  resolve: { vs: QUAD_VS, fs: RESOLVE_FS, blend: OVER, depthTest: true, depthFunc: THREE.AlwaysDepth,
    depthWrite: true, quad: true },
  basic: { fs: BASIC_FS, blend: { blending: THREE.CustomBlending, blendSrc: THREE.OneFactor, blendDst: THREE.ZeroFactor },
    depthTest: true, depthWrite: true },
};
const EWA = ['vis', 'acc', 'resolve'];
const EWA_SOLID = ['vis', 'acc', 'geo', 'resolve'];

// One object's splatting; its constants come from setParams (frame.splat_presets.default,
// or .legacy: the rules before issue 14).
export class Splatter {
  constructor(renderer) {
    this.renderer = renderer;
    const gl = renderer.getContext();
    this.floatBlend = !!gl.getExtension('EXT_float_blend');
    gl.getExtension('EXT_color_buffer_float');
    this.size = [0, 0];
    const v = x => ({ value: x });
    this.uniforms = {
      viewM: v(new THREE.Matrix4()), fpx: v(1), W: v(1), H: v(1), near: v(0.1), far: v(100),
      lowpass: v(0), lowpassMax: v(true), sigmaRel: v(0.5), depthTol: v(1.0), viewPower: v(0),
      twoSided: v(false), hasNrm: v(false), basic: v(false), priorDepth: v(null), vis: v(null),
      acc0: v(null), acc1: v(null), acc2: v(null), geo: v(null), edgeAlpha: v(true), edgeW0: v(1), edgeSlope: v(2),
      solidRho: v(0), mag0: v(1.5), mag1: v(3),
      lit: v(false), camRot: v(new THREE.Matrix3()), eye: v(new THREE.Vector3()),
      mDiffuse: v(new THREE.Vector3(1, 1, 1)), mSpecular: v(new THREE.Vector3()), mEmissive: v(new THREE.Vector3()),
      mAmbient: v(0.2), mShininess: v(0.2),
    };
    this.lighting = false;
    Object.assign(this.uniforms, lightUniforms());
    this.materials = {};
    for (const [name, p] of Object.entries(PASSES)) {
      this.materials[name] = new THREE.RawShaderMaterial(Object.assign({
        glslVersion: THREE.GLSL3, vertexShader: p.vs || SETUP, fragmentShader: p.fs, uniforms: this.uniforms,
        depthTest: !!p.depthTest, depthWrite: !!p.depthWrite, side: THREE.DoubleSide,
      }, p.blend, p.depthFunc !== undefined ? { depthFunc: p.depthFunc } : {}));
    }
    this.quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), this.materials.resolve);
    this.quad.frustumCulled = false;
    this.quadScene = new THREE.Scene();
    this.quadScene.add(this.quad);
    this.orthoCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.objScene = new THREE.Scene();
  }

  // The splatting constants of pyafx.draw.splat (payload.py splat_presets), and whether
  // the samples are lit (render's dibr_lighting) with which material (shading.POINT_MATERIAL).
  setParams(p, lighting) {
    const u = this.uniforms;
    this.lighting = !!lighting;
    if (lighting) {
      const m = lighting.material;
      u.mDiffuse.value.fromArray(m.diffuse); u.mSpecular.value.fromArray(m.specular);
      u.mEmissive.value.fromArray(m.emissive); u.mAmbient.value = m.ambient; u.mShininess.value = m.shininess;
    }
    u.lowpass.value = p.lowpass_var_px2;
    u.lowpassMax.value = p.lowpass_mode === 'max';
    u.sigmaRel.value = p.kernel_sigma_rel;
    u.depthTol.value = p.depth_tolerance;
    u.viewPower.value = p.view_weight;
    u.edgeAlpha.value = p.edge_alpha;
    u.edgeW0.value = p.edge_w0;
    u.edgeSlope.value = p.edge_slope;
    u.solidRho.value = p.edge_alpha ? p.edge_solid_rho : 0;
    [u.mag0.value, u.mag1.value] = p.edge_solid_mag;
  }

  setLights(lights) { setLights(this.uniforms, lights); }

  setSize(w, h) {
    if (this.size[0] === w && this.size[1] === h) return;
    this.size = [w, h];
    if (this.targets) for (const t of Object.values(this.targets)) t.dispose();
    const opts = { type: THREE.FloatType, minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter,
      depthBuffer: false, generateMipmaps: false };
    this.targets = {
      vis: new THREE.WebGLRenderTarget(w, h, Object.assign({ format: THREE.RGFormat }, opts)),
      acc: new THREE.WebGLMultipleRenderTargets(w, h, 3, opts),
      geo: new THREE.WebGLRenderTarget(w, h, Object.assign({ format: THREE.RGFormat }, opts)),
    };
    this.uniforms.geo.value = this.targets.geo.texture;
    [this.uniforms.acc0.value, this.uniforms.acc1.value, this.uniforms.acc2.value] = this.targets.acc.texture;
    this.uniforms.vis.value = this.targets.vis.texture;
  }

  // A Surfels object from the frame → one point sprite per surfel.
  makeObject(s) {
    const g = new THREE.BufferGeometry();
    const attrs = [['position', s.positions, 3], ['iCol', s.colors, 4], ['iU', s.axis_u, 3], ['iV', s.axis_v, 3],
      ['iN', s.normals || new Float32Array(s.count * 3), 3]];
    for (const [name, a, k] of attrs) g.setAttribute(name, new THREE.BufferAttribute(a, k));
    const mesh = new THREE.Points(g, this.materials.acc);
    mesh.frustumCulled = false;
    mesh.userData.hasNrm = !!s.normals;
    return mesh;
  }

  // Splat one object into `target` (colour + depth texture) seen by `camera`.
  draw(obj, camera, target, fpx, quality, sceneDepth) {
    const r = this.renderer, u = this.uniforms;
    this.setSize(target.width, target.height);
    u.viewM.value.copy(camera.matrixWorldInverse);
    u.fpx.value = fpx; u.W.value = target.width; u.H.value = target.height;
    u.near.value = camera.near; u.far.value = camera.far;
    u.hasNrm.value = obj.userData.hasNrm;
    u.basic.value = quality === 'basic';
    u.priorDepth.value = sceneDepth;
    u.lit.value = this.lighting && obj.userData.hasNrm;
    u.camRot.value.setFromMatrix4(camera.matrixWorld);
    u.eye.value.setFromMatrixPosition(camera.matrixWorld);
    this.objScene.add(obj);
    for (const name of quality === 'basic' ? ['basic'] : (u.solidRho.value > 0 ? EWA_SOLID : EWA)) {
      const p = PASSES[name];
      r.setRenderTarget(p.target ? this.targets[p.target] : target);
      if (p.clear) { r.setClearColor(0x000000, 0); r.clear(true, false, false); }
      if (p.quad) {
        r.render(this.quadScene, this.orthoCam);
      } else {
        obj.material = this.materials[name];
        r.render(this.objScene, camera);
      }
    }
    this.objScene.remove(obj);
  }
}
