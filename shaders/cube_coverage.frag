// 255 where the nearest surface is a front face, 128 where it is a back face (the voxel may
// be inside closed geometry); the clear value 0 means nothing was drawn.
out vec4 coverage;

void main() { coverage = gl_FrontFacing ? vec4(1.0) : vec4(0.5, 0.5, 0.5, 1.0); }
