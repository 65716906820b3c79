#include "spu_sim/job_trace.h"

namespace aof::spu {

std::string_view dmaKindName(DmaKind kind) {
  switch (kind) {
    case DmaKind::Get:
      return "get";
    case DmaKind::Put:
      return "put";
    case DmaKind::GetList:
      return "getl";
    case DmaKind::PutList:
      return "putl";
  }
  return "?";
}

}  // namespace aof::spu
