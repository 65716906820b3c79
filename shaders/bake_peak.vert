// The peak microbenchmark (bake_bench peak): a grid of small triangles in tile pixels, one
// instance per atlas tile, no clipping, depth as in the bake: cube_coverage.frag's linear
// depth follows clip w, so w carries the vertex's depth (1.1 to 2.9; inverseFar = 1/3).
layout(location = 0) in vec3 position;  // x, y in tile pixels, z depth in [-1, 1]
uniform int tileSize;
uniform ivec2 tiles;  // atlas columns, rows
uniform vec2 atlasSize;

void main() {
  int column = gl_InstanceID % tiles.x;
  int row = (gl_InstanceID / tiles.x) % tiles.y;
  vec2 pixel = position.xy + vec2(float(column), float(row)) * float(tileSize);
  float w = 2.0 + position.z;
  gl_Position = vec4((pixel / atlasSize * 2.0 - 1.0) * w, position.z * w, w);
}
