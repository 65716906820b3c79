#include "server/journal.h"

#include <gtest/gtest.h>

#include <fstream>

namespace aof::server {

TEST(Journal, NewestVersionWinsTornLinesAreSkipped) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("aofield_journal_test_" + std::to_string(::getpid()));
  {
    Journal j(file, {});
    j.append({{"id", "a"}, {"version", 1}, {"job", {{"state", "queued"}}}});
    j.append({{"id", "b"}, {"version", 1}, {"job", {{"state", "queued"}}}});
    j.append({{"id", "a"}, {"version", 3}, {"job", {{"state", "done"}}}});
    j.append(
        {{"id", "a"}, {"version", 2}, {"job", {{"state", "running"}}}});  // written late, older
    j.append({{"id", "c"}, {"version", 1}, {"job", {{"state", "queued"}}}});
    j.append({{"id", "c"}, {"version", 2}, {"deleted", true}});
  }
  {
    std::ofstream(file, std::ios::app)
        << R"({"id": "b", "version": 2, "job": {"sta)";  // a crash mid-write
  }
  JournalReplay r = Journal::replay(file);
  ASSERT_EQ(r.records.size(), 2u);
  EXPECT_EQ(r.skipped, 1u);
  EXPECT_EQ(r.records[0]["id"], "a");
  EXPECT_EQ(r.records[0]["job"]["state"], "done");
  EXPECT_EQ(r.records[1]["job"]["state"], "queued");
  {
    Journal compacted(file, r.records);
    compacted.append({{"id", "b"}, {"version", 5}, {"job", {{"state", "done"}}}});
  }
  r = Journal::replay(file);
  EXPECT_EQ(r.skipped, 0u);
  EXPECT_EQ(r.lines, 3u);
  EXPECT_EQ(r.records[1]["job"]["state"], "done");
  std::filesystem::remove(file);
}

}  // namespace aof::server
