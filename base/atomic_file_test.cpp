// Output files and directories that appear whole or not at all.
#include <unistd.h>

#include "base/atomic_file.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "base/error.h"

namespace aof {
namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("aof_atomic_test_" + std::to_string(::getpid()));
  TempDir() { fs::remove_all(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(StagedDirectory, ADirectoryMergesIntoTheOldOneAndFilesReplaceFiles) {
  TempDir t;
  const fs::path out = t.path / "report";
  put(out / "report.md", "old");
  put(out / "fields" / "stale.aofield", "stale");
  put(out / "kept.txt", "not ours");
  {
    StagedDirectory s(out);
    put(s.staging() / "report.md", "new");
    put(s.staging() / "fields" / "a" / "manifest.json", "{}");
    EXPECT_EQ(read(out / "report.md"), "old");  // nothing moves before commit
    s.commit("report.md");
  }
  EXPECT_EQ(read(out / "report.md"), "new");
  EXPECT_TRUE(fs::exists(out / "fields" / "a" / "manifest.json"));
  EXPECT_EQ(read(out / "fields" / "stale.aofield"), "stale");  // not ours to remove
  EXPECT_EQ(read(out / "kept.txt"), "not ours");
  size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out)) ++entries;
  EXPECT_EQ(entries, 3u);  // report.md, fields, kept.txt: no staging directory left
  // A second commit merges again, replacing the file it names.
  {
    StagedDirectory s(out);
    put(s.staging() / "fields" / "a" / "manifest.json", "{\"v\": 2}");
    s.commit();
  }
  EXPECT_EQ(read(out / "fields" / "a" / "manifest.json"), "{\"v\": 2}");
}

TEST(StagedDirectory, WhatIsInTheWayLeavesEverythingAsItWas) {
  TempDir t;
  const fs::path out = t.path / "report";
  put(out / "report.md", "old");
  fs::create_directories(out / "results.csv");  // a directory where a file goes
  {
    StagedDirectory s(out);
    put(s.staging() / "report.md", "new");
    put(s.staging() / "results.csv", "a,b");
    EXPECT_THROW(s.commit("report.md"), Error);
  }
  EXPECT_EQ(read(out / "report.md"), "old");
  EXPECT_TRUE(fs::is_directory(out / "results.csv"));
  {
    StagedDirectory s(out);
    put(s.staging() / "results.csv" / "x", "a directory where a file is");
    put(out / "plain", "file");
    put(s.staging() / "plain" / "y", "");
    EXPECT_THROW(s.commit(), Error);
  }
  EXPECT_EQ(read(out / "plain"), "file");
}

TEST(StagedDirectory, AFailedWriteNamesTheFileAsTheUserWillKnowIt) {
  TempDir t;
  StagedDirectory s(t.path / "out");
  try {
    s.fill([&] { throw Error((s.staging() / "Box.aofield.exr").string() + ": write failed"); });
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              (t.path / "out" / "Box.aofield.exr").string() + ": write failed");
  }
}

TEST(StagedDirectory, AbandonedRemovesTheDirectoriesItMade) {
  TempDir t;
  {
    StagedDirectory s(t.path / "a" / "b");
    put(s.staging() / "fields" / "x", "1");
  }
  EXPECT_FALSE(fs::exists(t.path / "a"));
}

}  // namespace
}  // namespace aof
