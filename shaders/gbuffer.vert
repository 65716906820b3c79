// G-buffer pass: positions arrive relative to the camera's eye (subtracted in double on the
// CPU) so that precision does not depend on where the scene sits in the world.
layout(location = 0) in vec3 position;  // world position - eye
layout(location = 1) in vec3 normal;    // world space
layout(location = 2) in uint node;
uniform mat4 viewProjection;  // projection * rotation of worldToCamera (no translation)
uniform mat3 worldToCameraRotation;
out vec3 viewPosition;
out vec3 worldNormal;
flat out uint nodeIndex;

void main() {
  viewPosition = worldToCameraRotation * position;
  worldNormal = normal;
  nodeIndex = node;
  gl_Position = viewProjection * vec4(position, 1.0);
}
