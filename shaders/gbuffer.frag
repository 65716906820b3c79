// Writes (world normal facing the viewer, view depth) and the node index.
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
  objectId = uvec4(nodeIndex, 0u, 0u, 0u);
}
