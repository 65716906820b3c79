#include "spu_sim/receiver_classes.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

namespace aof::spu {

ReceiverClasses receiverClasses(std::span<const std::vector<std::uint8_t>> selfSets,
                                std::size_t nodeCount) {
  const std::size_t fields = selfSets.size();
  auto member = [&](std::size_t f, std::size_t node) {
    return node < selfSets[f].size() && selfSets[f][node];
  };
  // Rank the fields from the largest set down: a node's chain (the ranks of the sets that
  // hold it, ascending) runs from its outermost set inwards, and sorting the chains puts
  // every set's members next to each other.
  std::vector<std::size_t> size(fields, 0);
  for (std::size_t f = 0; f < fields; ++f)
    for (std::size_t node = 0; node < nodeCount; ++node) size[f] += member(f, node);
  std::vector<std::size_t> byRank(fields);
  std::iota(byRank.begin(), byRank.end(), 0);
  std::stable_sort(byRank.begin(), byRank.end(),
                   [&](std::size_t a, std::size_t b) { return size[a] > size[b]; });

  std::vector<std::vector<std::uint32_t>> chainOfNode(nodeCount);
  for (std::size_t node = 0; node < nodeCount; ++node)
    for (std::size_t rank = 0; rank < fields; ++rank)
      if (member(byRank[rank], node)) chainOfNode[node].push_back(static_cast<std::uint32_t>(rank));
  std::map<std::vector<std::uint32_t>, std::uint32_t> classOfChain{
      {{}, 0}};  // class 0: no field's own
  for (const auto& chain : chainOfNode) classOfChain.emplace(chain, 0);
  if (classOfChain.size() > 0xFFFF)
    throw std::invalid_argument("receiver classes: more than 65535 classes");
  std::uint32_t next = 0;
  for (auto& [chain, id] : classOfChain) id = next++;

  ReceiverClasses out;
  out.classOfNode.resize(nodeCount);
  for (std::size_t node = 0; node < nodeCount; ++node)
    out.classOfNode[node] = static_cast<std::uint16_t>(classOfChain.at(chainOfNode[node]));
  out.ownRange.resize(fields);
  for (std::size_t rank = 0; rank < fields; ++rank) {
    ReceiverClasses::Range& r = out.ownRange[byRank[rank]];
    bool found = false;
    for (const auto& [chain, id] : classOfChain)
      if (std::find(chain.begin(), chain.end(), rank) != chain.end()) {
        r.first = found ? std::min(r.first, id) : id;
        r.last = found ? std::max(r.last, id) : id;
        found = true;
      }
    for (const auto& [chain, id] : classOfChain) {
      const bool inRange = r.first <= id && id <= r.last;
      const bool holds = std::find(chain.begin(), chain.end(), rank) != chain.end();
      if (inRange != holds)
        throw std::invalid_argument(
            "receiver classes: the fields' own objects cannot be numbered as ranges (they are not "
            "subtrees)");
    }
  }
  return out;
}

}  // namespace aof::spu
