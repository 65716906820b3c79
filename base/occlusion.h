// The occlusion an AO-field cone casts on a receiver: the one statement of the two models
// that every engine (reference, GL shader, SPU kernel) implements and is tested against.
//
// A cone of width A (occluded fraction of the hemisphere) is a spherical cap of solid angle
// 2 pi A, i.e. half-angle s with cos s = 1 - A.  The receiver's normal makes angle b with the
// cap's axis (cosB = n . d).  Occlusion is the cosine-weighted fraction of the hemisphere
// the cap blocks, o = (1/pi) * integral over the cap above the horizon of max(0, n . w) dw.
#pragma once

namespace aof {

enum class OcclusionModel { Cone, Cap };

// The simple cone: o = A * max(0, cosB).
double coneOcclusion(double A, double cosB);

// The exact cap (Snyder 1996, "Area light sources for real-time graphics"; the same integral
// as the illuminance of a sphere light with the horizon handled, Lagarde & de Rousiers 2014):
//   cap fully above the horizon (b + s <= pi/2):  o = sin^2 s * cos b
//   cap fully below (b - s >= pi/2):              o = 0
//   otherwise, with x = cot s and y = -x cot b:
//     o = (1/pi) [ (cos b * acos(y) - x sin b sqrt(1 - y^2)) sin^2 s + atan(sin b sqrt(1 - y^2) /
//     x) ]
// At A = 1 (the whole upper hemisphere of the cap's axis) this is (1 + cos b) / 2.
// A is clamped to [0, 1] and cosB to [-1, 1]; the result lies in [0, 1] and is never NaN.
double capOcclusion(double A, double cosB);

double occlusion(OcclusionModel model, double A, double cosB);

}  // namespace aof
