// Many cubemap faces per draw: each vertex carries its position (relative to the object's
// centre) and the code slot * 6 + face of the tile it is drawn into, so one draw renders a
// batch of voxels' six faces into an atlas; clip distances confine each face to its tile.
layout(location = 0) in vec3 position;
layout(location = 1) in int code;
uniform int tileSize;
uniform vec2 atlasSize;
uniform vec4 eyes[64];  // per slot: eye (object centre relative) and far plane

const vec3 kForward[6] = vec3[6](vec3(1.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0),
                                 vec3(0.0, -1.0, 0.0), vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0));
const vec3 kUp[6] = vec3[6](vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 0.0, -1.0),
                            vec3(0.0, 0.0, 1.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0));

void main() {
  int slot = code / 6;
  int face = code - slot * 6;
  vec3 p = position - eyes[slot].xyz;
  vec3 F = kForward[face];
  vec3 U = kUp[face];
  vec3 R = cross(F, U);
  vec3 view = vec3(dot(R, p), dot(U, p), -dot(F, p));
  float f = eyes[slot].w;
  float n = f * 1.0e-5;
  vec4 clip = vec4(view.x, view.y, (f + n) / (n - f) * view.z + 2.0 * f * n / (n - f), -view.z);
  gl_ClipDistance[0] = clip.w + clip.x;
  gl_ClipDistance[1] = clip.w - clip.x;
  gl_ClipDistance[2] = clip.w + clip.y;
  gl_ClipDistance[3] = clip.w - clip.y;
  vec2 scale = vec2(float(tileSize)) / atlasSize;
  vec2 centre = (vec2(float(face), float(slot)) + 0.5) * 2.0 * float(tileSize) / atlasSize - 1.0;
  gl_Position = vec4(clip.xy * scale + centre * clip.w, clip.z, clip.w);
}
