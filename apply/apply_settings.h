// What every engine is told about how to apply fields.
#pragma once

#include <optional>
#include <string_view>

#include "apply/field_set.h"
#include "base/occlusion.h"

namespace aof::apply {

enum class OffsetScope { Self, All };

struct ApplySettings {
  OcclusionModel model = OcclusionModel::Cap;
  double normalOffset = 0.5;                    // voxels along the receiver normal
  OffsetScope offsetScope = OffsetScope::Self;  // Self: only pixels of the field's own object
  FieldFormat format = FieldFormat::Rgba8;
  bool decalOnSelf =
      false;  // a decal darkens its own object too (off: the object's own sides stay sharp)
};

std::optional<OcclusionModel> parseModel(std::string_view s);
std::optional<OffsetScope> parseOffsetScope(std::string_view s);
std::optional<FieldFormat> parseFieldFormat(std::string_view s);
std::string_view toString(OcclusionModel m);
std::string_view toString(OffsetScope s);
std::string_view toString(FieldFormat f);

}  // namespace aof::apply
