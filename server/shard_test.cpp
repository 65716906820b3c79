#include "server/shard.h"

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof::server {

namespace {
bake::ObjectPlan plan(const std::string& name, int node, int res, std::string stem = {}) {
  bake::ObjectPlan p;
  p.name = name;
  p.node = node;
  p.stem = stem.empty() ? name : stem;
  p.res = glm::ivec3(res);
  p.cube = 16;
  return p;
}
}  // namespace

TEST(Shard, Parse) {
  EXPECT_EQ(parseShard("2/8").index, 2);
  EXPECT_EQ(parseShard("2/8").count, 8);
  EXPECT_EQ(parseShard("1/1").count, 1);
  for (const char* bad : {"0/3", "4/3", "3", "/3", "1/", "a/b", "1/0", "-1/3", "1/3x"})
    EXPECT_THROW(parseShard(bad), Error) << bad;
}

TEST(Shard, DealIsBalancedCompleteAndDeterministic) {
  std::vector<bake::ObjectPlan> plans = {plan("A", 0, 8), plan("B", 1, 4), plan("C", 2, 4),
                                         plan("D", 3, 6), plan("E", 4, 4), plan("F", 5, 2)};
  const std::vector<int> deal = dealShards(plans, 3);
  EXPECT_EQ(deal, dealShards(plans, 3));
  std::vector<size_t> seen(plans.size(), 0);
  for (int k = 1; k <= 3; ++k)
    for (const bake::ObjectPlan& p : shareOf(plans, {k, 3})) ++seen[p.node];
  for (size_t n : seen) EXPECT_EQ(n, 1u);
  EXPECT_EQ(deal[0], 1);  // the largest goes first, to shard 1
  EXPECT_EQ(deal[3], 2);
  // more shards than objects: some shares are empty, none is lost
  size_t total = 0;
  for (int k = 1; k <= 10; ++k) total += shareOf(plans, {k, 10}).size();
  EXPECT_EQ(total, plans.size());
}

TEST(Shard, ClashingFileNamesStayTogether) {
  std::vector<bake::ObjectPlan> plans = {plan("a b", 0, 8, "a_b"), plan("a_b", 1, 8, "a_b_1"),
                                         plan("c", 2, 8)};
  const std::vector<int> deal = dealShards(plans, 3);
  EXPECT_EQ(deal[0], deal[1]);
  EXPECT_NE(deal[0], deal[2]);
}

}  // namespace aof::server
