#include "server/field_cache.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "base/atomic_file.h"
#include "base/hash.h"
#include "server/request_error.h"

namespace aof::server {
namespace {
namespace fs = std::filesystem;

// A cache directory holding one entry of one file, laid out as FieldCache::store writes it.
struct OneEntryCache {
  fs::path dir;
  std::string key = std::string(64, 'c');
  std::string fileName = "field.aofield";
  std::string bytes = "the runtime field's bytes";

  explicit OneEntryCache(const std::string& name)
      : dir(fs::temp_directory_path() / ("aofield_field_cache_test_" + name)) {
    fs::remove_all(dir);
    fs::create_directories(entry());
    std::ofstream(entry() / fileName, std::ios::binary) << bytes;
    CachedField f;
    f.key = key;
    f.files = {{"runtime", fileName}};
    f.sha256 = {{fileName, sha256File(entry() / fileName)}};
    f.sizes = {{fileName, bytes.size()}};
    f.settings = nlohmann::json::object();
    writeFileAtomically(entry() / "entry.json", f.toJson().dump(2) + "\n");
  }
  ~OneEntryCache() { fs::remove_all(dir); }
  fs::path entry() const { return dir / key.substr(0, 2) / key; }
  // The file's mtime moved a second on, its bytes unchanged: the cache must hash it again.
  void touch() const {
    struct stat st {};
    ASSERT_EQ(::stat((entry() / fileName).c_str(), &st), 0);
    const timespec times[2] = {st.st_atim, {st.st_mtim.tv_sec + 1, st.st_mtim.tv_nsec}};
    ASSERT_EQ(::utimensat(AT_FDCWD, (entry() / fileName).c_str(), times, 0), 0);
  }
};

// Takes every file handle the process may still open (under a soft limit lowered for the
// purpose) until destroyed: the state a flood of connections leaves a server in.
class AllFileHandlesTaken {
 public:
  AllFileHandlesTaken() {
    ::getrlimit(RLIMIT_NOFILE, &saved_);
    rlimit low = saved_;
    low.rlim_cur = std::min<rlim_t>(saved_.rlim_cur, 256);
    ::setrlimit(RLIMIT_NOFILE, &low);
    for (;;) {
      const int fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
      if (fd < 0) break;
      fds_.push_back(fd);
    }
    lastError_ = errno;
  }
  ~AllFileHandlesTaken() {
    for (int fd : fds_) ::close(fd);
    ::setrlimit(RLIMIT_NOFILE, &saved_);
  }
  int lastError() const { return lastError_; }

 private:
  rlimit saved_{};
  std::vector<int> fds_;
  int lastError_ = 0;
};

TEST(FieldCache, AnEntryItCannotOpenForWantOfFileHandlesIsKept) {
  OneEntryCache c("nofiles");
  FieldCache cache(c.dir);
  {
    AllFileHandlesTaken flood;
    ASSERT_EQ(flood.lastError(), EMFILE);
    FieldCache::Miss miss;
    EXPECT_FALSE(cache.lookup(c.key, &miss));  // entry.json cannot be opened
    EXPECT_FALSE(miss.dropped);
    EXPECT_NE(miss.why.find("cannot be opened just now"), std::string::npos) << miss.why;
  }
  ASSERT_TRUE(cache.lookup(c.key));
  // Opened once while handles are free, and a RequestError thrown: UBSan's first check of a
  // dynamic type (the shared ifstream's control block, the exception) needs a pipe, and with
  // no handle free it reports a false "invalid vptr"; once checked, a type is in its cache.
  ASSERT_TRUE(cache.openVerified(c.key, c.fileName));
  try {
    throw RequestError(503, "before the flood");
  } catch (const RequestError& e) {
    ASSERT_EQ(e.status(), 503);
  }
  // Its file changed on disk (mtime only) while no handle is free: it cannot be hashed again.
  c.touch();
  {
    AllFileHandlesTaken flood;
    FieldCache::Miss miss;
    EXPECT_FALSE(cache.lookup(c.key, &miss));
    EXPECT_FALSE(miss.dropped) << miss.why;
    try {
      cache.openVerified(c.key, c.fileName);
      ADD_FAILURE() << "openVerified opened a file with no handle free";
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), 503);
    }
  }
  EXPECT_TRUE(fs::exists(c.entry() / c.fileName));
  const std::optional<CachedField> f = cache.lookup(c.key);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->sha256.at(c.fileName), sha256File(c.entry() / c.fileName));
  EXPECT_EQ(cache.size(), 1u);
}

TEST(FieldCache, ACorruptEntryIsDroppedAndSaysWhy) {
  OneEntryCache c("corrupt");
  FieldCache cache(c.dir);
  ASSERT_TRUE(cache.lookup(c.key));
  {
    std::fstream f(c.entry() / c.fileName, std::ios::in | std::ios::out | std::ios::binary);
    f.put('T');  // same size, other bytes
  }
  c.touch();
  FieldCache::Miss miss;
  EXPECT_FALSE(cache.lookup(c.key, &miss));
  EXPECT_TRUE(miss.dropped);
  EXPECT_NE(miss.why.find("does not match its SHA-256"), std::string::npos) << miss.why;
  EXPECT_FALSE(cache.lookup(c.key));
  EXPECT_EQ(cache.size(), 0u);
}

}  // namespace
}  // namespace aof::server
