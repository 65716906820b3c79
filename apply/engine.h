// An apply engine turns a G-buffer and a set of fields into an AO image.  prepare() does
// the per-frame set-up a renderer would already have done (uploads); run() is the apply
// itself, what `--bench` times. run(out) writes into out and reuses its storage, as a renderer
// reuses its AO target frame after frame, so that repeated applies time the apply and not the
// allocation of fresh pages for the image.
#pragma once

#include <memory>
#include <string_view>

#include "apply/apply_settings.h"
#include "apply/field_set.h"
#include "base/gbuffer.h"
#include "gl/context.h"

namespace aof::apply {

class Engine {
 public:
  virtual ~Engine() = default;
  virtual std::string_view name() const = 0;
  virtual void prepare(const GBuffer& gbuffer, const FieldSet& fields,
                       const ApplySettings& settings) = 0;
  virtual void run(AoImage& out) = 0;
  AoImage run() {
    AoImage out;
    run(out);
    return out;
  }
};

// The plain scalar loop over pixels and fields: the oracle for every faster path.
std::unique_ptr<Engine> makeReferenceEngine();
// Deferred-light style: each field's box drawn over the G-buffer, blended multiplicatively.
// The context must stay current on the calling thread while the engine lives.
std::unique_ptr<Engine> makeGlEngine(gl::Context& ctx);

// A pixel the apply evaluates: a surface with a finite depth and a usable normal.
bool receiverAt(const GBuffer& g, size_t i, glm::dvec3* normal);

}  // namespace aof::apply
