#include "server/bake_request.h"

#include <gtest/gtest.h>

#include "server/request_error.h"

namespace aof::server {

namespace {
int statusOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const RequestError& e) {
    return e.status();
  }
  return 0;
}
}  // namespace

TEST(BakeRequest, JsonForm) {
  const BakeRequest r = parseJsonRequest(
      R"({"scene": "a/b.glb", "objects": ["Car"], "res": [8, 4, 2], "cube": 16, "padding": 0.5,)"
      R"( "boundary": "max", "method": "naive", "lod_error": 2.5})");
  EXPECT_EQ(r.scene, "a/b.glb");
  EXPECT_EQ(r.objects, std::vector<std::string>{"Car"});
  EXPECT_EQ(*r.res, glm::ivec3(8, 4, 2));
  EXPECT_EQ(*r.cube, 16);
  EXPECT_EQ(*r.padding, 0.5);
  EXPECT_EQ(r.boundary, Boundary::Max);
  EXPECT_EQ(r.lodError, 2.5);
  EXPECT_EQ(r.bakeOptions(gl::Backend::Auto).lodErrorTexels, 2.5);
  EXPECT_EQ(parseJsonRequest(R"({"scene": "a.glb"})").lodError, bake::BakeOptions{}.lodErrorTexels);
  const BakeRequest back = requestFromOptions(r.optionsJson());
  EXPECT_EQ(back.objects, r.objects);
  EXPECT_EQ(*back.res, *r.res);
  EXPECT_EQ(*back.padding, *r.padding);
  EXPECT_EQ(back.boundary, r.boundary);
  EXPECT_EQ(back.lodError, r.lodError);
}

TEST(BakeRequest, JsonRefusals) {
  for (const char* body : {"",
                           "{",
                           "[]",
                           "42",
                           R"({"objects": []})",
                           R"({"scene": 5})",
                           R"({"scene": "a.glb", "x": 1})",
                           R"({"scene": "a.glb", "res": [1, 2]})",
                           R"({"scene": "a.glb", "res": [1, 2, 0]})",
                           R"({"scene": "a.glb", "res": [1, 2, 1.5]})",
                           R"({"scene": "a.glb", "res": "8,8,8"})",
                           R"({"scene": "a.glb", "cube": 2})",
                           R"({"scene": "a.glb", "cube": "16"})",
                           R"({"scene": "a.glb", "padding": -1})",
                           R"({"scene": "a.glb", "boundary": "soft"})",
                           R"({"scene": "a.glb", "method": "magic"})",
                           R"({"scene": "a.glb", "objects": "Car"})",
                           R"({"scene": "a.glb", "objects": [1]})",
                           R"({"scene": "a.glb", "res": [1, 2, 99999999999]})",
                           R"({"scene": "a.glb", "lod_error": -0.5})",
                           R"({"scene": "a.glb", "lod_error": 9})",
                           R"({"scene": "a.glb", "lod_error": "1"})"})
    EXPECT_EQ(statusOf([&] { parseJsonRequest(body); }), 400) << body;
}

TEST(BakeRequest, QueryForm) {
  const BakeRequest r = parseUploadQuery({{"object", "A"},
                                          {"object", "B"},
                                          {"res", "4,5,6"},
                                          {"cube", "8"},
                                          {"padding", "0.10000000000000001"},
                                          {"lod_error", "0"},
                                          {"name", "x.glb"}});
  EXPECT_EQ(r.objects.size(), 2u);
  EXPECT_EQ(*r.res, glm::ivec3(4, 5, 6));
  EXPECT_EQ(*r.padding, 0.1);
  EXPECT_EQ(r.name, "x.glb");
  EXPECT_EQ(r.lodError, 0.0);
  for (const std::multimap<std::string, std::string>& q :
       std::vector<std::multimap<std::string, std::string>>{
           {{"res", "4,5"}},
           {{"res", "4,5,6,7"}},
           {{"cube", "8"}, {"cube", "16"}},
           {{"cube", "x"}},
           {{"padding", "nan"}},
           {{"lod_error", "nan"}},
           {{"lod_error", "8.5"}},
           {{"scene", "a.glb"}},
           {{"object", ""}},
           // kept in the journal's JSON: UTF-8 only
           {{"name", "\xff.glb"}},
           {{"object", "Car\xc3"}}})
    EXPECT_EQ(statusOf([&] { parseUploadQuery(q); }), 400) << q.begin()->first;
}

}  // namespace aof::server
