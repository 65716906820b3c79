#include "server/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aof::server {

using nlohmann::json;

JournalReplay Journal::replay(const std::filesystem::path& file) {
  JournalReplay r;
  std::ifstream in(file, std::ios::binary);
  if (!in) return r;
  std::map<std::string, size_t> slot;  // id -> index into `latest`
  std::vector<std::pair<uint64_t, json>> latest;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++r.lines;
    json rec = json::parse(line, nullptr, false);
    if (rec.is_discarded() || !rec.is_object() || !rec.contains("id") || !rec["id"].is_string() ||
        !rec.contains("version") || !rec["version"].is_number_unsigned() ||
        !(rec.contains("job") || rec.value("deleted", false))) {
      ++r.skipped;
      continue;
    }
    const std::string id = rec["id"].get<std::string>();
    const uint64_t version = rec["version"].get<uint64_t>();
    auto [it, fresh] = slot.emplace(id, latest.size());
    if (fresh)
      latest.emplace_back(version, std::move(rec));
    else if (version >= latest[it->second].first)
      latest[it->second] = {version, std::move(rec)};
  }
  for (auto& [version, rec] : latest)
    if (!rec.value("deleted", false)) r.records.push_back(std::move(rec));
  return r;
}

Journal::Journal(std::filesystem::path file, const std::vector<json>& records)
    : file_(std::move(file)) {
  // A crash during an earlier compaction leaves its temporary file (AtomicFile's naming).
  std::error_code ec;
  std::string prefix = ".";  // piece by piece: GCC 12's -Wrestrict misfires (bug 105329)
  prefix += file_.filename().string();
  prefix += ".tmp";
  std::vector<std::filesystem::path> stale;
  for (const auto& e : std::filesystem::directory_iterator(file_.parent_path(), ec))
    if (e.path().filename().string().starts_with(prefix)) stale.push_back(e.path());
  for (const auto& p : stale) std::filesystem::remove(p, ec);
  std::string text;
  for (const json& rec : records) text += rec.dump() + "\n";
  writeFileAtomically(file_, text);
  fd_ = ::open(file_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0)
    throw Error(file_.string() + ": cannot open the journal (" + std::strerror(errno) + ")");
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::append(const json& record) {
  const std::string line = record.dump() + "\n";
  std::lock_guard lock(mutex_);
  if (broken_)
    throw Error(file_.string() +
                ": the journal stopped accepting records after a write error; restart the server");
  broken_ = true;  // until this record is whole and on disk
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw Error(file_.string() + ": cannot append to the journal (" + std::strerror(errno) + ")");
    done += static_cast<size_t>(n);
  }
  if (::fdatasync(fd_) != 0)
    throw Error(file_.string() + ": cannot sync the journal (" + std::strerror(errno) + ")");
  broken_ = false;
}

}  // namespace aof::server
