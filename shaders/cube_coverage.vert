// Coverage render of one cubemap face: the eye sits at the voxel centre; positions are
// offset by it in the shader so that the projection sees eye-relative coordinates.
layout(location = 0) in vec3 position;
uniform mat4 faceViewProjection;
uniform vec3 eye;

void main() { gl_Position = faceViewProjection * vec4(position - eye, 1.0); }
