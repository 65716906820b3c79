// One decal applied to the G-buffer like a deferred light: the same steps as
// apply/decal_eval.cpp (the reference), multiplied into the AO target by blending.
uniform highp sampler2D normalDepth;  // xyz world normal, w view depth (GL row order)
uniform highp usampler2D objectIds;
uniform highp usampler2D selfMask;    // 1 where the node lies in this decal's subtree
uniform int selfMaskWidth;
uniform highp sampler2D decal;        // DECAL_FLOAT: RGBA32F layers 0..3; else DXT5 (A = layer 0, RGB = 1..3)
uniform vec2 imageSize;
uniform float tanHalfFov;
uniform mat4 decalFromCamera;
uniform ivec2 res;
uniform vec3 planeNormal;  // world, unit
uniform float below;       // kDecalBelow
uniform int onSelf;
out vec4 factor;

vec4 layersAt(ivec2 i) {
  vec4 c = texelFetch(decal, i, 0);
#if DECAL_FLOAT
  return c;
#else
  return vec4(c.a, c.r, c.g, c.b);
#endif
}

float layerOcclusion(vec4 layers, float w) {
  if (!(w >= -below && w <= 1.0)) return 0.0;
  if (w < 0.0) return layers.x * (1.0 + w / below);
  float x = w * 4.0;
  int k = min(int(x), 3);
  float f = x - float(k);
  float above = k + 1 < 4 ? layers[k + 1] : 0.0;
  return layers[k] * (1.0 - f) + above * f;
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
  bool self = texelFetch(selfMask, ivec2(int(id) % selfMaskWidth, int(id) / selfMaskWidth), 0).r != 0u;
  if (self && onSelf == 0) return;

  float ndcX = 2.0 * gl_FragCoord.x / imageSize.x - 1.0;
  float ndcY = 2.0 * gl_FragCoord.y / imageSize.y - 1.0;  // GL rows run bottom-up
  vec3 ray = vec3(ndcX * tanHalfFov * imageSize.x / imageSize.y, ndcY * tanHalfFov, -1.0);
  vec3 q = (decalFromCamera * vec4(ray * nd.w, 1.0)).xyz;
  if (!(q.x >= 0.0 && q.x <= 1.0 && q.y >= 0.0 && q.y <= 1.0)) return;

  vec2 g = clamp(q.xy * vec2(res) - 0.5, vec2(0.0), vec2(res - 1));
  ivec2 i0 = min(ivec2(floor(g)), res - 1);
  ivec2 i1 = min(i0 + 1, res - 1);
  vec2 t = g - vec2(i0);
  vec4 c = mix(mix(layersAt(i0), layersAt(ivec2(i1.x, i0.y)), t.x),
               mix(layersAt(ivec2(i0.x, i1.y)), layersAt(i1), t.x), t.y);
  float facing = 0.5 * (1.0 + clamp(dot(n, planeNormal), -1.0, 1.0));
  factor = vec4(1.0 - clamp(layerOcclusion(c, q.z) * facing, 0.0, 1.0));
}
