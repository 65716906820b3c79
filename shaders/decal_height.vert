// Decal height field: the object in decal space (s, t across the rectangle, w the height
// above the plane in units of the decal's height; transformed on the CPU in double), seen
// by a parallel projection along the plane's normal.
layout(location = 0) in vec3 decalPosition;
uniform vec2 depthRange;  // the w range of the object, mapped onto clip z -1..1
out float height;

void main() {
  height = decalPosition.z;
  float z = 2.0 * (decalPosition.z - depthRange.x) / (depthRange.y - depthRange.x) - 1.0;
  gl_Position = vec4(2.0 * decalPosition.xy - 1.0, z, 1.0);
}
