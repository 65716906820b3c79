// Writes (world normal facing the viewer, view depth) and the node index.  The depth test
// compares view depth / far, not the projection's window depth: with the near plane at 1e-5 of
// the far one, window depth keeps about 2^-24 z^2 / near of resolution at view depth z (0.01
// units 8 units away in a 20-unit scene), and the back faces of a closed mesh won through the
// front faces within that of a shared edge. Linear depth keeps 2^-24 of z.
uniform float inverseFar;
in vec3 viewPosition;
in vec3 worldNormal;
flat in uint nodeIndex;
layout(location = 0) out vec4 normalDepth;
layout(location = 1) out uvec4 objectId;

void main() {
  vec3 n = worldNormal;
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0);
  if (!gl_FrontFacing) n = -n;
  normalDepth = vec4(n, -viewPosition.z);
  gl_FragDepth = -viewPosition.z * inverseFar;
  objectId = uvec4(nodeIndex, 0u, 0u, 0u);
}
