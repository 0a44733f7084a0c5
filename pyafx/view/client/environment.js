// The VRML97 environment of the picture: the Background (sky and ground gradients and the
// panorama cube, pyafx/draw/background.py) painted behind everything, and Fog
// (pyafx/draw/fog.py) applied to what was drawn, by eye distance from the depth buffer.
// The same maths as the CPU renderer, per pixel: the ray through the pixel centre, the
// gradient tables interpolated linearly over the angle from the zenith / nadir, the
// panorama's nearest texel, VRML's LINEAR / EXPONENTIAL fog factor.
import * as THREE from 'three';

//: Most gradient entries drawn (sky or ground); payload.py refuses to send more.
export const MAX_GRADIENT = 32;

// Panorama faces as (name, major axis, sign) and the face coordinates (u right, w up)
// as seen from the cube's centre: render/background.py FACES and _face_lookup.
const FACES = [
  ['front', 2, -1, 'v.x', 'v.y'], ['back', 2, 1, '-v.x', 'v.y'],
  ['left', 0, -1, '-v.z', 'v.y'], ['right', 0, 1, 'v.z', 'v.y'],
  ['top', 1, 1, 'v.x', 'v.z'], ['bottom', 1, -1, 'v.x', '-v.z'],
];

const HEAD = 'precision highp float;\nprecision highp int;\n';

// The world ray through this pixel's centre (render/camera.py ray_directions).
const RAY = `
uniform mat3 camRot;          // camera → world rotation
uniform float W, H, fpx;
vec3 pixelRay() {
  vec2 p = vec2(gl_FragCoord.x, H - gl_FragCoord.y);      // pixel centre, y down
  return normalize(camRot * vec3((p.x - 0.5 * W) / fpx, -(p.y - 0.5 * H) / fpx, -1.0));
}
`;

const BACKGROUND_FS = HEAD + RAY + `
uniform mat3 bgRot;           // the Background's frame: d_bg = bgRotᵀ d
uniform int nSky, nGround;
uniform float skyK[${MAX_GRADIENT}], groundK[${MAX_GRADIENT}];
uniform vec3 skyC[${MAX_GRADIENT}], groundC[${MAX_GRADIENT}];
uniform bool groundAngles;
uniform float groundLimit;
${FACES.map(([n]) => `uniform sampler2D face_${n};\nuniform bool has_${n};`).join('\n')}
out vec4 outColor;

// np.interp over the knots (clamped at both ends)
vec3 gradient(float angle, float K[${MAX_GRADIENT}], vec3 C[${MAX_GRADIENT}], int n) {
  if (n <= 1 || angle <= K[0]) return C[0];
  for (int i = 1; i < ${MAX_GRADIENT}; i++) {
    if (i >= n) break;
    if (angle <= K[i]) return mix(C[i - 1], C[i], (angle - K[i - 1]) / max(K[i] - K[i - 1], 1e-30));
  }
  return C[n - 1];
}

vec4 faceTexel(sampler2D img, float u, float w) {
  ivec2 size = textureSize(img, 0);
  int x = clamp(int((u + 1.0) / 2.0 * float(size.x)), 0, size.x - 1);
  int y = clamp(int((1.0 - (w + 1.0) / 2.0) * float(size.y)), 0, size.y - 1);
  return texelFetch(img, ivec2(x, y), 0);
}

vec4 panorama(vec3 d) {
  vec3 ad = abs(d);
  int major = ad.x >= ad.y && ad.x >= ad.z ? 0 : (ad.y >= ad.z ? 1 : 2);   // argmax, first wins
  float s = d[major] >= 0.0 ? 1.0 : -1.0;
  vec3 v = d / ad[major];
${FACES.map(([n, axis, sign, u, w]) =>
    `  if (has_${n} && major == ${axis} && s == ${sign}.0) return faceTexel(face_${n}, ${u}, ${w});`).join('\n')}
  return vec4(0.0);
}

void main() {
  vec3 d = pixelRay() * bgRot;
  float up = clamp(d.y, -1.0, 1.0);
  vec3 rgb = gradient(acos(up), skyK, skyC, nSky);
  if (nGround > 0) {
    float fromNadir = acos(-up);
    bool under = groundAngles ? fromNadir <= groundLimit : fromNadir < 1.5707963267948966;
    if (under) rgb = gradient(fromNadir, groundK, groundC, nGround);
  }
  vec4 p = panorama(d);
  outColor = vec4(p.rgb * p.a + rgb * (1.0 - p.a), 1.0);
}
`;

const FOG_FS = HEAD + RAY + `
uniform sampler2D color, depth;
uniform float near, far, range;
uniform bool exponential;
uniform vec3 fogColor;
out vec4 outColor;
void main() {
  ivec2 ij = ivec2(gl_FragCoord.xy);
  vec4 c = texelFetch(color, ij, 0);            // premultiplied
  float zw = texelFetch(depth, ij, 0).r;
  if (zw >= 1.0) { outColor = c; return; }      // nothing drawn: the background is not fogged
  float z = far * near / (far - zw * (far - near));   // view-axis distance
  vec2 p = vec2(gl_FragCoord.x, H - gl_FragCoord.y);
  float dist = z * length(vec3((p.x - 0.5 * W) / fpx, (p.y - 0.5 * H) / fpx, 1.0));
  float f = exponential ? (dist < range ? exp(-dist / max(range - dist, 1e-30)) : 0.0) : (range - dist) / range;
  f = clamp(f, 0.0, 1.0);
  outColor = vec4(c.rgb * f + fogColor * (1.0 - f) * c.a, c.a);
}
`;

const QUAD_VS = HEAD + 'in vec3 position;\nvoid main() { gl_Position = vec4(position.xy, 0.0, 1.0); }\n';

function faceTexture(img) {
  const t = new THREE.DataTexture(img, img.shape[1], img.shape[0]);
  t.minFilter = THREE.NearestFilter;
  t.magFilter = THREE.NearestFilter;
  t.generateMipmaps = false;
  t.flipY = false;
  t.unpackAlignment = 1;
  t.needsUpdate = true;
  return t;
}

export class Environment {
  constructor(renderer) {
    this.renderer = renderer;
    const v = x => ({ value: x });
    const ray = { camRot: v(new THREE.Matrix3()), W: v(1), H: v(1), fpx: v(1) };
    const zeros = () => new Array(MAX_GRADIENT).fill(0);
    const vecs = () => Array.from({ length: MAX_GRADIENT }, () => new THREE.Vector3());
    this.bgUniforms = Object.assign({}, ray, {
      bgRot: v(new THREE.Matrix3()), nSky: v(1), nGround: v(0), skyK: v(zeros()), groundK: v(zeros()),
      skyC: v(vecs()), groundC: v(vecs()), groundAngles: v(false), groundLimit: v(0),
    });
    for (const [n] of FACES) { this.bgUniforms[`face_${n}`] = v(null); this.bgUniforms[`has_${n}`] = v(false); }
    this.fogUniforms = Object.assign({}, ray, {
      color: v(null), depth: v(null), near: v(0.1), far: v(100), range: v(1), exponential: v(false),
      fogColor: v(new THREE.Vector3()),
    });
    const quad = (fs, uniforms) => {
      const m = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), new THREE.RawShaderMaterial({
        glslVersion: THREE.GLSL3, vertexShader: QUAD_VS, fragmentShader: fs, uniforms,
        depthTest: false, depthWrite: false, blending: THREE.NoBlending }));
      m.frustumCulled = false;
      const s = new THREE.Scene();
      s.add(m);
      return s;
    };
    this.bgScene = quad(BACKGROUND_FS, this.bgUniforms);
    this.fogScene = quad(FOG_FS, this.fogUniforms);
    this.orthoCam = new THREE.OrthographicCamera(-1, 1, 1, -1, 0, 1);
    this.faceTextures = [];
    this.spec = null;
    this.fog = null;
  }

  // The frame's background_spec and fog (payload.py); face images become textures.
  setFrame(f) {
    for (const t of this.faceTextures) t.dispose();
    this.faceTextures = [];
    this.spec = f.background_spec;
    this.fog = f.fog;
    const u = this.bgUniforms;
    if (this.spec) {
      const s = this.spec;
      const fill = (K, C, knots, colors) => {
        knots.forEach((k, i) => { K.value[i] = k; });
        colors.forEach((c, i) => C.value[i].fromArray(c));
      };
      fill(u.skyK, u.skyC, s.sky_knots, s.sky_colors);
      fill(u.groundK, u.groundC, s.ground_knots, s.ground_colors);
      u.nSky.value = s.sky_colors.length;
      u.nGround.value = s.ground_colors.length;
      u.groundAngles.value = s.ground_limit !== null;
      u.groundLimit.value = s.ground_limit === null ? 0 : s.ground_limit;
      u.bgRot.value.set(...s.rotation.flat());
      for (const [n] of FACES) {
        const img = s.faces[n];
        u[`has_${n}`].value = !!img;
        u[`face_${n}`].value = img ? faceTexture(img) : null;
        if (img) this.faceTextures.push(u[`face_${n}`].value);
      }
    }
    if (this.fog) {
      const g = this.fogUniforms;
      g.fogColor.value.fromArray(this.fog.color);
      g.range.value = this.fog.visibility_range;
      g.exponential.value = this.fog.fog_type.toUpperCase() === 'EXPONENTIAL';
    }
  }

  _ray(uniforms, camera, w, h, fpx) {
    uniforms.camRot.value.setFromMatrix4(camera.matrixWorld);
    uniforms.W.value = w; uniforms.H.value = h; uniforms.fpx.value = fpx;
  }

  // Paint the Background's gradients / panorama into `target` (opaque); false: none to paint.
  drawBackground(target, camera, fpx) {
    if (!this.spec) return false;
    this._ray(this.bgUniforms, camera, target.width, target.height, fpx);
    this.renderer.setRenderTarget(target);
    this.renderer.render(this.bgScene, this.orthoCam);
    return true;
  }

  // `src` (colour + depth texture) fogged into `dst`; false: no fog (dst untouched).
  applyFog(src, dst, camera, fpx) {
    if (!this.fog) return false;
    const g = this.fogUniforms;
    this._ray(g, camera, src.width, src.height, fpx);
    g.color.value = src.texture;
    g.depth.value = src.depthTexture;
    g.near.value = camera.near; g.far.value = camera.far;
    this.renderer.setRenderTarget(dst);
    this.renderer.render(this.fogScene, this.orthoCam);
    return true;
  }
}
