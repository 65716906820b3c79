// The occlusion models of base/occlusion.h, line for line (see its derivation).
const float kPi = 3.14159265358979;

float coneOcclusion(float A, float cosB) { return clamp(A, 0.0, 1.0) * clamp(cosB, 0.0, 1.0); }

float capOcclusion(float A, float cosB) {
  A = clamp(A, 0.0, 1.0);
  cosB = clamp(cosB, -1.0, 1.0);
  float cosS = 1.0 - A;
  float sin2S = A * (2.0 - A);
  float sinS = sqrt(sin2S);
  float sinB = sqrt(max(0.0, 1.0 - cosB * cosB));
  if (cosB >= sinS) return clamp(sin2S * cosB, 0.0, 1.0);
  if (cosB <= -sinS) return 0.0;
  float x = cosS / sinS;
  float y = clamp(-x * cosB / sinB, -1.0, 1.0);
  float root = sqrt(max(0.0, 1.0 - y * y));
  float e = (cosB * acos(y) - x * sinB * root) * sin2S + atan(sinB * root, x);
  return clamp(e / kPi, 0.0, 1.0);
}
