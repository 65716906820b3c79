// Reduces each voxel's six atlas tiles to its cone sums: solid-angle-weighted direction and
// covered solid angle, and the back-facing part.  One work group per voxel, an 8 x 8 block of
// invocations that steps over the tiles' texels in 8 x 8 strides; each texel's weighted
// direction comes from a table (CubemapTable, the same numbers the other methods sum).  Every
// invocation sums a fixed set of texels, then a fixed reduction tree: deterministic.
layout(local_size_x = 8, local_size_y = 8) in;
uniform highp sampler2D atlas;
uniform int tileSize;
// Per texel of the six faces, face-major then row-major: (solid angle * direction, solid angle).
layout(std430, binding = 1) readonly buffer Weighted { vec4 weighted[]; };
layout(std430, binding = 2) writeonly buffer Sums { vec4 sums[]; };  // 2 per voxel
shared vec4 partialDir[64];
shared float partialBack[64];

void main() {
  int slot = int(gl_WorkGroupID.x);
  int lane = int(gl_LocalInvocationIndex);
  int n = tileSize;
  vec4 dir = vec4(0.0);
  float back = 0.0;
  for (int face = 0; face < 6; ++face)
    for (int j = int(gl_LocalInvocationID.y); j < n; j += 8)
      for (int i = int(gl_LocalInvocationID.x); i < n; i += 8) {
        float code = texelFetch(atlas, ivec2(face * n + i, slot * n + j), 0).r;
        vec4 w = weighted[(face * n + j) * n + i];
        dir += code > 0.0 ? w : vec4(0.0);
        back += code > 0.0 && code < 0.75 ? w.w : 0.0;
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
