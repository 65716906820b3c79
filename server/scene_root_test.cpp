#include "server/scene_root.h"

#include <gtest/gtest.h>

#include <fstream>

#include "server/request_error.h"

namespace aof::server {
namespace fs = std::filesystem;

namespace {

int statusOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const RequestError& e) {
    return e.status();
  }
  return 0;
}

std::span<const std::byte> bytesOf(const std::string& s) {
  return std::as_bytes(std::span(s.data(), s.size()));
}

struct Tree {
  fs::path top =
      fs::temp_directory_path() / ("aofield_scene_root_test_" + std::to_string(::getpid()));
  Tree() {
    fs::remove_all(top);
    fs::create_directories(top / "root" / "sub");
    fs::create_directories(top / "outside");
    std::ofstream(top / "root" / "sub" / "a.glb") << "x";
    std::ofstream(top / "outside" / "secret.glb") << "x";
    fs::create_symlink(top / "outside" / "secret.glb", top / "root" / "escape.glb");
    fs::create_symlink(top / "root" / "sub" / "a.glb", top / "root" / "inside.glb");
  }
  ~Tree() { fs::remove_all(top); }
};

}  // namespace

TEST(SceneRoot, Resolve) {
  Tree t;
  SceneRoot root(t.top / "root");
  EXPECT_EQ(root.resolve("sub/a.glb"), fs::canonical(t.top / "root" / "sub" / "a.glb"));
  EXPECT_EQ(root.resolve((t.top / "root" / "sub" / "a.glb").string()),
            fs::canonical(t.top / "root" / "sub" / "a.glb"));
  EXPECT_EQ(root.resolve("inside.glb"), fs::canonical(t.top / "root" / "sub" / "a.glb"));
  EXPECT_EQ(statusOf([&] { root.resolve("../outside/secret.glb"); }), 403);
  EXPECT_EQ(statusOf([&] { root.resolve("sub/../../outside/secret.glb"); }), 403);
  EXPECT_EQ(statusOf([&] { root.resolve((t.top / "outside" / "secret.glb").string()); }), 403);
  EXPECT_EQ(statusOf([&] { root.resolve("/etc/passwd.glb"); }), 403);
  EXPECT_EQ(statusOf([&] { root.resolve("escape.glb"); }), 403);
  EXPECT_EQ(statusOf([&] { root.resolve("missing.glb"); }), 404);
  EXPECT_EQ(statusOf([&] { root.resolve("sub/a.txt"); }), 400);
  EXPECT_EQ(statusOf([&] { root.resolve(""); }), 400);
}

TEST(SceneRoot, ExternalFiles) {
  Tree t;
  SceneRoot root(t.top / "root");
  const fs::path scene = fs::canonical(t.top / "root" / "sub" / "a.glb");
  auto doc = [](const std::string& uri) {
    return R"({"asset": {"version": "2.0"}, "buffers": [{"uri": ")" + uri + R"("}]})";
  };
  EXPECT_EQ(statusOf([&] { root.checkExternalFiles(bytesOf(doc("a.bin")), scene); }), 0);
  EXPECT_EQ(statusOf([&] { root.checkExternalFiles(bytesOf(doc("../inside.glb")), scene); }), 0);
  EXPECT_EQ(statusOf([&] {
              root.checkExternalFiles(bytesOf(doc("data:application/octet-stream;base64,AAAA")),
                                      scene);
            }),
            0);
  EXPECT_EQ(
      statusOf([&] { root.checkExternalFiles(bytesOf(doc("../../outside/secret.glb")), scene); }),
      403);
  EXPECT_EQ(statusOf([&] {
              root.checkExternalFiles(bytesOf(doc("%2E%2E/%2E%2E/outside/secret.glb")), scene);
            }),
            403);
  EXPECT_EQ(statusOf([&] { root.checkExternalFiles(bytesOf(doc("/etc/passwd")), scene); }), 403);
  EXPECT_EQ(statusOf([&] { root.checkExternalFiles(bytesOf(doc("../escape.glb")), scene); }), 403);
  EXPECT_EQ(
      statusOf([&] { root.checkExternalFiles(bytesOf(doc("http://example.com/a.bin")), scene); }),
      403);
  EXPECT_EQ(statusOf([&] { checkSelfContained(bytesOf(doc("a.bin")), "upload.glb"); }), 400);
  EXPECT_EQ(statusOf([&] { checkSelfContained(bytesOf(doc("data:,")), "upload.glb"); }), 0);
  EXPECT_EQ(statusOf([&] { checkSelfContained(bytesOf("{not json"), "upload.glb"); }), 400);
}

}  // namespace aof::server
