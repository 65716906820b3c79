// Reduces each voxel's six atlas tiles to its cone sums: solid-angle-weighted direction and
// covered solid angle, and the back-facing part.  One work group per voxel; every invocation
// sums a fixed set of texels, then a fixed reduction tree: deterministic.
layout(local_size_x = 64) in;
uniform highp sampler2D atlas;
uniform int tileSize;
layout(std430, binding = 1) readonly buffer SolidAngles { float solidAngle[]; };  // per texel of a face
layout(std430, binding = 2) writeonly buffer Sums { vec4 sums[]; };               // 2 per voxel
shared vec4 partialDir[64];
shared float partialBack[64];

const vec3 kForward[6] = vec3[6](vec3(1.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0),
                                 vec3(0.0, -1.0, 0.0), vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0));
const vec3 kUp[6] = vec3[6](vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 0.0, -1.0),
                            vec3(0.0, 0.0, 1.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0));

void main() {
  int slot = int(gl_WorkGroupID.x);
  int lane = int(gl_LocalInvocationID.x);
  int n = tileSize;
  int texels = 6 * n * n;
  vec4 dir = vec4(0.0);
  float back = 0.0;
  for (int t = lane; t < texels; t += 64) {
    int face = t / (n * n);
    int k = t - face * n * n;
    int j = k / n;
    int i = k - j * n;
    float code = texelFetch(atlas, ivec2(face * n + i, slot * n + j), 0).r;
    if (code == 0.0) continue;
    float w = solidAngle[k];
    vec3 F = kForward[face];
    vec3 U = kUp[face];
    vec3 R = cross(F, U);
    float u = -1.0 + (float(i) + 0.5) * 2.0 / float(n);
    float v = -1.0 + (float(j) + 0.5) * 2.0 / float(n);
    dir += vec4(w * normalize(F + u * R + v * U), w);
    if (code < 0.75) back += w;
  }
  partialDir[lane] = dir;
  partialBack[lane] = back;
  barrier();
  for (int stride = 32; stride > 0; stride /= 2) {
    if (lane < stride) {
      partialDir[lane] += partialDir[lane + stride];
      partialBack[lane] += partialBack[lane + stride];
    }
    barrier();
  }
  if (lane == 0) {
    sums[2 * slot] = partialDir[0];
    sums[2 * slot + 1] = vec4(partialBack[0], 0.0, 0.0, 0.0);
  }
}
