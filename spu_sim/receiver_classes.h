// The G-buffer's object ids as the SPU jobs see them: 16-bit receiver classes numbered so
// that each field's own object (its node's subtree) is one range [first, last] of classes.
// Nodes that belong to the same fields share a class, so there are few classes, and the
// kernel's "is this pixel the field's own object" test is two compares, not a table look-up.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace aof::spu {

struct ReceiverClasses {
  std::vector<std::uint16_t> classOfNode;  // per scene node; ids past the end are class 0
  struct Range {
    std::uint32_t first = 1, last = 0;  // empty when first > last
  };
  std::vector<Range> ownRange;  // per field

  std::uint16_t classOf(std::uint32_t node) const {
    return node < classOfNode.size() ? classOfNode[node] : 0;
  }
};

// selfSets[f][node] != 0: node lies in field f's subtree. Subtrees of one tree are nested or
// disjoint, which makes the ranges possible; sets that cannot be ranges throw
// std::invalid_argument.
ReceiverClasses receiverClasses(std::span<const std::vector<std::uint8_t>> selfSets,
                                std::size_t nodeCount);

}  // namespace aof::spu
