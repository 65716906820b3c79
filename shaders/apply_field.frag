// One field applied to the G-buffer like a deferred light: the same steps as
// apply/field_eval.cpp (the reference), multiplied into the AO target by blending.
uniform highp sampler2D normalDepth;  // xyz world normal, w view depth (GL row order)
uniform highp usampler2D objectIds;
uniform highp usampler2D selfMask;    // 1 where the node lies in this field's subtree
uniform int selfMaskWidth;
#if FIELD_FLOAT
uniform highp sampler3D field;        // RGBA32F: axis, A
#else
uniform highp sampler3D field;        // RGBA8: axis * 0.5 + 0.5, A
#endif
uniform vec2 imageSize;
uniform float tanHalfFov;
uniform mat4 objectFromCamera;
uniform vec3 boxMin;
uniform vec3 boxMax;
uniform vec3 voxelSize;
uniform ivec3 res;
uniform mat3 normalToVoxel;  // diag(1 / voxelSize) * linear(objectFromWorld)
uniform mat3 axisToWorld;    // linear(worldFromObject)
uniform float normalOffset;
uniform int offsetAll;
uniform int model;  // 0 cone, 1 cap
out vec4 factor;
// SHORTEST_AXIS: apply::kShortestAxis (apply/field_eval.h), defined by the engine.

#include "occlusion.glsl"

vec4 texelAt(ivec3 i) {
#if FIELD_FLOAT
  return texelFetch(field, i, 0);
#else
  return texelFetch(field, i, 0);  // unorm8 fetched as byte / 255
#endif
}

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  factor = vec4(1.0);
  uint id = texelFetch(objectIds, pixel, 0).r;
  vec4 nd = texelFetch(normalDepth, pixel, 0);
  if (id == 0xFFFFFFFFu || !(nd.w < 3.0e38)) return;
  float len = length(nd.xyz);
  if (!(len >= 1.0e-6) || !(len < 3.0e38)) return;
  vec3 n = nd.xyz / len;

  float ndcX = 2.0 * gl_FragCoord.x / imageSize.x - 1.0;
  float ndcY = 2.0 * gl_FragCoord.y / imageSize.y - 1.0;  // GL rows run bottom-up
  vec3 ray = vec3(ndcX * tanHalfFov * imageSize.x / imageSize.y, ndcY * tanHalfFov, -1.0);
  vec3 q = (objectFromCamera * vec4(ray * nd.w, 1.0)).xyz;
  if (any(lessThan(q, boxMin)) || any(greaterThan(q, boxMax))) return;

  vec3 g = (q - boxMin) / voxelSize - 0.5;
  bool self = texelFetch(selfMask, ivec2(int(id) % selfMaskWidth, int(id) / selfMaskWidth), 0).r != 0u;
  if (normalOffset != 0.0 && (self || offsetAll != 0)) {
    vec3 v = normalToVoxel * n;
    float vl = length(v);
    if (vl > 0.0) g += normalOffset * v / vl;
  }
  vec3 top = vec3(res - 1);
  g = clamp(g, vec3(0.0), top);
  ivec3 i0 = min(ivec3(floor(g)), res - 1);
  ivec3 i1 = min(i0 + 1, res - 1);
  vec3 t = g - vec3(i0);
  vec4 c000 = texelAt(i0);
  vec4 c100 = texelAt(ivec3(i1.x, i0.y, i0.z));
  vec4 c010 = texelAt(ivec3(i0.x, i1.y, i0.z));
  vec4 c110 = texelAt(ivec3(i1.x, i1.y, i0.z));
  vec4 c001 = texelAt(ivec3(i0.x, i0.y, i1.z));
  vec4 c101 = texelAt(ivec3(i1.x, i0.y, i1.z));
  vec4 c011 = texelAt(ivec3(i0.x, i1.y, i1.z));
  vec4 c111 = texelAt(i1);
  vec4 c = mix(mix(mix(c000, c100, t.x), mix(c010, c110, t.x), t.y),
               mix(mix(c001, c101, t.x), mix(c011, c111, t.x), t.y), t.z);
#if FIELD_FLOAT
  vec3 axis = c.xyz;
#else
  vec3 axis = c.xyz * 2.0 - 1.0;
#endif
  vec3 axisWorld = axisToWorld * axis;
  float al = length(axisWorld);
  float cosB = (length(axis) > SHORTEST_AXIS && al > 0.0) ? dot(n, axisWorld) / al : 0.0;
  float o = model == 0 ? coneOcclusion(c.w, cosB) : capOcclusion(c.w, cosB);
  factor = vec4(1.0 - o);
}
