#include "server/shard.h"

#include <algorithm>
#include <charconv>
#include <map>

#include "base/error.h"
#include "base/hash.h"

namespace aof::server {

Shard parseShard(const std::string& text) {
  const std::string usage =
      "--shard '" + text + "': expected K/N with 1 <= K <= N (for example 2/8)";
  const size_t slash = text.find('/');
  if (slash == std::string::npos) throw Error(usage);
  Shard s;
  auto parse = [&](const std::string& part, int& v) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || ec != std::errc() || end != part.data() + part.size()) throw Error(usage);
  };
  parse(text.substr(0, slash), s.index);
  parse(text.substr(slash + 1), s.count);
  if (s.count < 1 || s.count > 100000 || s.index < 1 || s.index > s.count) throw Error(usage);
  return s;
}

std::vector<int> dealShards(const std::vector<bake::ObjectPlan>& plans, int count) {
  // Nodes whose file names clash (the planner appends "_<node index>") travel together, so
  // that each shard names its files as the whole bake does.
  std::map<std::string, std::vector<size_t>> units;
  for (size_t i = 0; i < plans.size(); ++i) {
    const std::string& stem = plans[i].stem;
    std::string suffix = "_";
    suffix += std::to_string(plans[i].node);
    const bool suffixed = stem.size() > suffix.size() &&
                          stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0;
    units[suffixed ? stem.substr(0, stem.size() - suffix.size()) : stem].push_back(i);
  }
  struct Unit {
    double work = 0.0;
    std::string name;  // the first node's: node names are unique within a scene
    std::vector<size_t> members;
  };
  std::vector<Unit> order;
  for (auto& [base, members] : units) {
    Unit u;
    u.members = members;
    u.name = plans[members.front()].name;
    for (size_t i : members)
      u.work += static_cast<double>(plans[i].res.x) * plans[i].res.y * plans[i].res.z *
                plans[i].cube * plans[i].cube;
    order.push_back(std::move(u));
  }
  std::sort(order.begin(), order.end(), [](const Unit& a, const Unit& b) {
    if (a.work != b.work) return a.work > b.work;
    return a.name < b.name;
  });
  std::vector<double> load(count, 0.0);
  std::vector<int> shard(plans.size(), 1);
  for (const Unit& u : order) {
    const int best = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    load[best] += u.work;
    for (size_t i : u.members) shard[i] = best + 1;
  }
  return shard;
}

std::vector<bake::ObjectPlan> shareOf(const std::vector<bake::ObjectPlan>& plans, const Shard& s) {
  const std::vector<int> deal = dealShards(plans, s.count);
  std::vector<bake::ObjectPlan> share;
  for (size_t i = 0; i < plans.size(); ++i)
    if (deal[i] == s.index) share.push_back(plans[i]);
  return share;
}

nlohmann::json shardJson(const Shard& s, const std::vector<bake::ObjectPlan>& all,
                         const std::vector<bake::DecalPlan>& decals,
                         const bake::BakeOptions& options) {
  nlohmann::json names = nlohmann::json::array();
  Sha256 plan;
  for (const bake::ObjectPlan& p : all) {
    names.push_back(p.name);
    plan.update(p.name + "\n" + bake::bakeKey(p, options) + "\n");
  }
  for (const bake::DecalPlan& d : decals) {
    names.push_back(d.name);
    plan.update(d.name + "\n" + bake::decalBakeKey(d, options) + "\n");
  }
  return {{"index", s.index}, {"count", s.count}, {"objects", names}, {"plan", plan.hex()}};
}

}  // namespace aof::server
