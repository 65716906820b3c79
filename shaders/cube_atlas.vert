// Many cubemap faces per draw: each vertex carries its clip-space position in its face's
// camera (computed on the CPU, where the vertex is copied for that face anyway) and the code
// slot * 6 + face of the atlas tile it is drawn into; clip distances confine each face to its
// tile.  No per-vertex table look-ups: on llvmpipe the vertex stage runs on the calling thread.
layout(location = 0) in vec4 clip;
layout(location = 1) in int code;
uniform int tileSize;
uniform vec2 atlasSize;

void main() {
  int slot = code / 6;
  int face = code - slot * 6;
  gl_ClipDistance[0] = clip.w + clip.x;
  gl_ClipDistance[1] = clip.w - clip.x;
  gl_ClipDistance[2] = clip.w + clip.y;
  gl_ClipDistance[3] = clip.w - clip.y;
  vec2 scale = vec2(float(tileSize)) / atlasSize;
  vec2 centre = (vec2(float(face), float(slot)) + 0.5) * 2.0 * float(tileSize) / atlasSize - 1.0;
  gl_Position = vec4(clip.xy * scale + centre * clip.w, clip.z, clip.w);
}
