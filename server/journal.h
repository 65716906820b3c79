// The server's durable record of its jobs: DATA/journal.jsonl, one JSON object per line, each
// the whole state of one job at a version ({"id", "version", "job"} or {"id", "version",
// "deleted": true}).  A line is written and fdatasync'ed before the change it records is
// acknowledged; on start the file is replayed (lines a crash tore are skipped), the newest
// version of each job wins, and the file is rewritten compacted.
#pragma once

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace aof::server {

struct JournalReplay {
  std::vector<nlohmann::json>
      records;  // the newest record of each live job, in order of first appearance
  size_t lines = 0;
  size_t skipped = 0;  // lines that were not a valid record
};

class Journal {
 public:
  static JournalReplay replay(const std::filesystem::path& file);
  // Rewrites `file` atomically to hold one record per job, then opens it for appending.
  Journal(std::filesystem::path file, const std::vector<nlohmann::json>& records);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  // Appends one record durably; thread-safe; throws aof::Error when the disk refuses.
  void append(const nlohmann::json& record);
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::mutex mutex_;
  int fd_ = -1;
  bool broken_ = false;  // a write failed part-way: appending more could glue records together
};

}  // namespace aof::server
