// The surface's height w and a coverage flag; the depth test keeps the top surface (front
// pass) or the bottom one (back pass).
in float height;
layout(location = 0) out vec4 heightCoverage;

void main() { heightCoverage = vec4(height, 1.0, 0.0, 0.0); }
