// The field's box, already in clip space (transformed in double on the CPU).
layout(location = 0) in vec4 clipPosition;

void main() { gl_Position = clipPosition; }
