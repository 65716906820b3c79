// The report's decal section: for each decal of the scene, its error against truth on the
// receivers it covers next to a field of the same memory for the same object, and the
// talk's two artifacts before and after their fixes (docs/decals.md).
#pragma once

#include <filesystem>
#include <span>
#include <string>

#include "base/gbuffer.h"
#include "base/scene.h"
#include "gl/context.h"

namespace aof::report {

struct DecalStudyView {
  std::string camera;
  const GBuffer* gbuffer = nullptr;
  const AoImage* truth = nullptr;
};

struct DecalStudy {
  std::string markdown;             // the section, empty when the scene has no decal
  std::string csv;                  // decals.csv
  std::vector<std::string> images;  // written into outDir
};

// `fieldsDir`: the report's default bake (its fields are applied with every decal variant,
// so the error is the image's error); variants are baked under outDir / "decals".
DecalStudy studyDecals(const Scene& scene, std::span<const DecalStudyView> views,
                       const std::filesystem::path& fieldsDir, const std::filesystem::path& outDir,
                       gl::Backend backend);

}  // namespace aof::report
