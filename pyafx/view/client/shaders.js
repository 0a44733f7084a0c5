// GLSL of the pyafx viewer's meshes: the VRML97 lighting equation and texturing rules of
// pyafx/draw/shading.py and pyafx/draw/mesh_draw.py, line by line, so that the
// browser's picture and `pyafx render`'s agree. The MultiTexture combiner comes from
// the server (api/multitexture.glsl, generated from pyafx/view/glsl.py's table).

import * as THREE from 'three';

export const MAX_LIGHTS = 8;
export const OPAQUE_ALPHA = 1.0 - 1.0 / 512.0;

export function meshVertexShader(nUv) {
  let decl = '', assign = '';
  for (let k = 0; k < nUv; k++) {
    decl += `in vec2 uv${k};\nout vec2 vUv${k};\n`;
    assign += `  vUv${k} = uv${k};\n`;
  }
  return `precision highp float;
uniform mat4 modelMatrix, viewMatrix, projectionMatrix;
in vec3 position;
in vec3 normal;
in vec4 color;
${decl}
out vec3 vPos;
out vec3 vNormal;
out vec4 vColor;
void main() {
  vPos = position;          // world space: meshes arrive transformed
  vNormal = normal;
  vColor = color;
${assign}
  gl_Position = projectionMatrix * viewMatrix * vec4(position, 1.0);
}
`;
}

export const LIGHTING = `
uniform int nLights;
uniform int lType[${MAX_LIGHTS}];          // 0 directional, 1 point, 2 spot
uniform vec3 lColor[${MAX_LIGHTS}];
uniform float lIntensity[${MAX_LIGHTS}];
uniform float lAmbient[${MAX_LIGHTS}];
uniform vec3 lDir[${MAX_LIGHTS}];
uniform vec3 lLoc[${MAX_LIGHTS}];
uniform vec3 lAtt[${MAX_LIGHTS}];
uniform float lRadius[${MAX_LIGHTS}];
uniform float lBeam[${MAX_LIGHTS}];
uniform float lCut[${MAX_LIGHTS}];
uniform vec3 mDiffuse, mSpecular, mEmissive;
uniform float mAmbient, mShininess;

float spotFactor(vec3 L, int i) {
  vec3 S = normalize(lDir[i]);
  float angle = acos(clamp(-dot(L, S), -1.0, 1.0));
  float cut = lCut[i];
  float beam = min(lBeam[i], cut);
  float o = angle <= beam ? 1.0 : 0.0;
  if (cut > beam && angle > beam && angle < cut) o = (angle - cut) / (beam - cut);
  if (angle >= cut) o = 0.0;
  return o;
}

// shading.light_vrml97 for one point
void lightVRML(vec3 P, vec3 N, vec3 V, vec3 OD, out vec3 diff, out vec3 spec) {
  diff = mEmissive;
  spec = vec3(0.0);
  bool wantSpec = any(greaterThan(mSpecular, vec3(0.0)));
  float expo = mShininess * 128.0;
  for (int i = 0; i < ${MAX_LIGHTS}; i++) {
    if (i >= nLights) break;
    vec3 L;
    float factor = 1.0;
    if (lType[i] == 0) {
      L = normalize(-lDir[i]);
    } else {
      vec3 tl = lLoc[i] - P;
      float dL = length(tl);
      L = tl / max(dL, 1e-30);
      factor = 1.0 / max(lAtt[i].x + (lAtt[i].y + lAtt[i].z * dL) * dL, 1.0);
      if (dL > lRadius[i]) factor = 0.0;
      if (lType[i] == 2) factor *= spotFactor(L, i);
    }
    float NL = dot(N, L);
    float k = (max(NL, 0.0) * lIntensity[i] + lAmbient[i] * mAmbient) * factor;
    diff += (k * OD) * lColor[i];
    if (wantSpec) {
      vec3 H = normalize(L + V);
      float NH = max(dot(N, H), 0.0);
      float sp = expo > 0.0 ? pow(NH, expo) : 1.0;
      if (NL <= 0.0) sp = 0.0;
      spec += (sp * lIntensity[i] * factor) * (mSpecular * lColor[i]);
    }
  }
}
`;

// One fragment shader per mesh kind: the stage count, each stage's constants and the
// VRML97-single-texture flag are baked in (sampler arrays cannot be indexed in a loop).
export function meshFragmentShader(info, mtGlsl) {
  const t = info.textures;
  const stages = t ? t.stages : [];
  let samplers = '', body = '';
  stages.forEach((st, k) => {
    samplers += `uniform sampler2D tex${k};\nuniform mat3 tt${k};\n`;
    const uv = info.texcoords.length ? `vUv${st.texcoord}` : 'vec2(0.0)';
    // the level of detail as render/texture.py computes it (not the GPU's own rule):
    // lod = log2 of the longer screen-derivative of (s·W, t·H), 0 when magnified
    body += st.texture === null ? `  vec4 A${k} = vec4(1.0);\n` :
      `  vec2 st${k} = (tt${k} * vec3(${uv}, 1.0)).xy;
  vec2 sz${k} = vec2(textureSize(tex${k}, 0));
  vec2 dx${k} = dFdx(st${k}) * sz${k}, dy${k} = dFdy(st${k}) * sz${k};
  float rho${k} = max(dot(dx${k}, dx${k}), dot(dy${k}, dy${k}));
  vec4 A${k} = textureLod(tex${k}, st${k}, rho${k} > 1.0 ? 0.5 * log2(rho${k}) : 0.0);\n`;
  });
  const vrml97 = t && t.vrml97;
  let combine = '';
  if (t && !vrml97) {
    // stage codes are uniforms (one program serves every mode combination: SwiftShader
    // compiles a program in ~100 ms); only the stage count and texture slots are baked in
    combine += `  vec4 prev = D;\n  vec4 factor = vec4(mtColor, mtAlpha);\n`;
    stages.forEach((st, k) => {
      samplers += `uniform int mode${k}, func${k}, src${k}, asrc${k};\nuniform bool skip${k}, useCam${k};\nuniform vec4 cam${k};\n`;
      combine += `  if (!skip${k}) {
    vec4 arg2 = useCam${k} ? cam${k} : vec4(src(src${k}, prev, D, S, factor).rgb, src(asrc${k}, prev, D, S, factor).a);
    prev = mt_combine(A${k}, arg2, mode${k}, func${k}, prev, D.a, mtAlpha);
  }\n`;
    });
    combine += `  vec4 res = clamp(prev, 0.0, 1.0);\n`;
  }
  let uvIn = '';
  for (let k = 0; k < info.texcoords.length; k++) uvIn += `in vec2 vUv${k};\n`;
  return `precision highp float;
precision highp int;
${mtGlsl}
${LIGHTING}
in vec3 vPos;
in vec3 vNormal;
in vec4 vColor;
${uvIn}
uniform vec3 eye;
uniform bool hasMaterial, hasColor, twoSided;
uniform float mTransparency;
uniform int alphaMode;           // 0 AUTO/BLEND, 1 MASK, 2 OPAQUE
uniform float alphaCutoff;
uniform vec3 mtColor;
uniform float mtAlpha;
uniform bool mtTransparent, usesSpecular;
uniform int nComp0;
${samplers}
out vec4 outColor;

vec4 src(int code, vec4 prev, vec4 D, vec3 S, vec4 factor) {
  if (code == 1) return D;
  if (code == 2) return vec4(S, 1.0);
  if (code == 3) return factor;
  return prev;
}

void main() {
${body}
  vec3 base_rgb = hasColor ? vColor.rgb : (hasMaterial ? mDiffuse : vec3(1.0));
  float base_alpha = 1.0 - (hasMaterial ? mTransparency : 0.0);
  if (hasColor) base_alpha *= vColor.a;
  vec3 od = base_rgb;
  float alpha = base_alpha;
${vrml97 ? `  od = nComp0 >= 3 ? A0.rgb : A0.r * base_rgb;
  alpha = (nComp0 == 2 || nComp0 == 4) ? A0.a : base_alpha;` : ''}
  vec3 diff, specl;
  if (hasMaterial) {
    vec3 N = normalize(vNormal);
    vec3 V = normalize(eye - vPos);
    if (twoSided && dot(N, V) < 0.0) N = -N;
    lightVRML(vPos, N, V, od, diff, specl);
  } else {
    diff = od;
    specl = vec3(0.0);
  }
  vec4 o;
${t && !vrml97 ? `  vec4 D = vec4(clamp(diff, 0.0, 1.0), alpha);
  vec3 S = clamp(specl, 0.0, 1.0);
${combine}
  o.rgb = usesSpecular ? res.rgb : res.rgb + specl;
  o.a = (mtTransparent || alphaMode == 1) ? res.a : alpha;` : `  o = vec4(diff + specl, alpha);`}
  o = clamp(o, 0.0, 1.0);
  if (alphaMode == 1) o.a = o.a >= alphaCutoff ? 1.0 : 0.0;
  else if (alphaMode == 2) o.a = 1.0;
  if (o.a >= ${OPAQUE_ALPHA.toFixed(9)}) o.a = 1.0;
  if (o.a <= 0.0) discard;
  outColor = vec4(o.rgb * o.a, o.a);     // premultiplied: the target blends "over"
}
`;
}

export const UNLIT_VS = `precision highp float;
uniform mat4 modelMatrix, viewMatrix, projectionMatrix;
in vec3 position;
in vec4 color;
out vec4 vColor;
void main() {
  vColor = color;
  gl_PointSize = 1.0;
  gl_Position = projectionMatrix * viewMatrix * vec4(position, 1.0);
}
`;

export const UNLIT_FS = `precision highp float;
in vec4 vColor;
out vec4 outColor;
void main() {
  vec4 c = clamp(vColor, 0.0, 1.0);
  if (c.a <= 0.0) discard;
  outColor = vec4(c.rgb * c.a, c.a);
}
`;

export const QUAD_VS = `precision highp float;
in vec3 position;
void main() { gl_Position = vec4(position.xy, 0.0, 1.0); }
`;

export const BLIT_FS = `precision highp float;
uniform sampler2D src;
out vec4 outColor;
void main() { outColor = texelFetch(src, ivec2(gl_FragCoord.xy), 0); }
`;

// The uniforms of LIGHTING's lights, one set per lit object.
export function lightUniforms() {
  const u = {
    nLights: { value: 0 }, lType: { value: [] }, lColor: { value: [] }, lIntensity: { value: [] },
    lAmbient: { value: [] }, lDir: { value: [] }, lLoc: { value: [] }, lAtt: { value: [] },
    lRadius: { value: [] }, lBeam: { value: [] }, lCut: { value: [] },
  };
  for (let i = 0; i < MAX_LIGHTS; i++) {
    u.lType.value.push(0); u.lColor.value.push(new THREE.Vector3()); u.lIntensity.value.push(0);
    u.lAmbient.value.push(0); u.lDir.value.push(new THREE.Vector3(0, 0, -1)); u.lLoc.value.push(new THREE.Vector3());
    u.lAtt.value.push(new THREE.Vector3(1, 0, 0)); u.lRadius.value.push(0); u.lBeam.value.push(0); u.lCut.value.push(0);
  }
  return u;
}

const LIGHT_TYPES = { DirectionalLight: 0, PointLight: 1, SpotLight: 2 };

// Fill lightUniforms() `u` with lights as payload.py _light_json writes them.
export function setLights(u, lights) {
  const n = Math.min(lights.length, MAX_LIGHTS);
  u.nLights.value = n;
  for (let i = 0; i < n; i++) {
    const l = lights[i];
    u.lType.value[i] = LIGHT_TYPES[l.type];
    u.lColor.value[i].fromArray(l.color);
    u.lIntensity.value[i] = l.intensity;
    u.lAmbient.value[i] = l.ambient;
    if (l.direction) u.lDir.value[i].fromArray(l.direction);
    if (l.location) u.lLoc.value[i].fromArray(l.location);
    if (l.attenuation) u.lAtt.value[i].fromArray(l.attenuation);
    u.lRadius.value[i] = l.radius || 0;
    u.lBeam.value[i] = l.beam || 0;
    u.lCut.value[i] = l.cutoff || 0;
  }
}
