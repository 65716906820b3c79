#include <cmath>

#include "apply/decal_eval.h"
#include "apply/engine.h"
#include "apply/field_eval.h"

namespace aof::apply {

bool receiverAt(const GBuffer& g, size_t i, glm::dvec3* normal) {
  if (g.isBackground(i)) return false;
  const glm::dvec3 n(g.normal[i]);
  const double len = glm::length(n);
  if (!std::isfinite(len) || len < 1e-6) return false;
  *normal = n / len;
  return true;
}

namespace {

class ReferenceEngine final : public Engine {
 public:
  std::string_view name() const override { return "reference"; }
  void prepare(const GBuffer& g, const FieldSet& f, const ApplySettings& s) override {
    gbuffer_ = &g;
    fields_ = &f;
    settings_ = s;
  }

  using Engine::run;
  void run(AoImage& out) override {
    const GBuffer& g = *gbuffer_;
    out.width = g.width();
    out.height = g.height();
    out.ao.assign(g.pixels(), 1.0f);
    out.valid.assign(g.pixels(), 0.0f);
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const size_t i = g.index(x, y);
        glm::dvec3 n;
        if (!receiverAt(g, i, &n)) continue;
        const glm::dvec3 p = g.worldPoint(x, y);
        double ao = 1.0;
        for (const FieldInstance& f : fields_->fields) {
          const bool self = g.objectId[i] < f.isSelf.size() && f.isSelf[g.objectId[i]];
          ao *= 1.0 - fieldOcclusion(f, p, n, self, settings_);
        }
        for (const DecalInstance& d : fields_->decals) {
          const bool self = g.objectId[i] < d.isSelf.size() && d.isSelf[g.objectId[i]];
          ao *= 1.0 - decalOcclusion(d, p, n, self, settings_);
        }
        out.ao[i] = static_cast<float>(ao);
        out.valid[i] = 1.0f;
      }
    out.stdErr.clear();
  }

 private:
  const GBuffer* gbuffer_ = nullptr;
  const FieldSet* fields_ = nullptr;
  ApplySettings settings_;
};

}  // namespace

std::unique_ptr<Engine> makeReferenceEngine() {
  return std::make_unique<ReferenceEngine>();
}

}  // namespace aof::apply
