// 255 where the nearest surface is a front face, 128 where it is a back face (the voxel may
// be inside closed geometry); the clear value 0 means nothing was drawn.
//
// Depth is the distance along the face's axis over the draw's largest far plane (clip w is
// that distance, and gl_FragCoord.w = 1 / w), not the projection's window depth, whose
// resolution with near = 1e-5 far (depth_range.h) is about 2^-24 z^2 / near and could not tell
// a front face from a back face 1e-3 of the object's size behind it.  A back face's depth is
// raised by COINCIDENT_FACES of itself, so that where a front and a back face coincide (a
// double-sided sheet: bake::kCoincidentFaces, bake_gl/cone.h) the front face is the nearest.
uniform float inverseFar;
out vec4 coverage;

void main() {
  coverage = gl_FrontFacing ? vec4(1.0) : vec4(0.5, 0.5, 0.5, 1.0);
  float depth = inverseFar / gl_FragCoord.w;
  gl_FragDepth = gl_FrontFacing ? depth : depth * (1.0 + COINCIDENT_FACES);
}
