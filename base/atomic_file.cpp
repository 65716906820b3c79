#include "base/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>
#include <string>

#include "base/error.h"

namespace aof {
namespace {

std::filesystem::path temporaryName(const std::filesystem::path& target) {
  std::random_device rd;
  const unsigned long tag =
      (static_cast<unsigned long>(rd()) << 16) ^ static_cast<unsigned long>(::getpid());
  // Appended piece by piece: GCC 12's -Wrestrict misfires on `"." + std::string&&`
  // (GCC bug 105329).
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp";
  name += std::to_string(tag);
  return target.parent_path() / name;
}

void syncPath(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.empty() ? "." : p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target)
    : target_(std::move(target)), temp_(temporaryName(target_)) {}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::write(std::span<const std::byte> bytes) {
  const int fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(target_.string() + ": cannot create (" + std::strerror(errno) + ")");
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      throw Error(target_.string() + ": write failed (" + std::strerror(e) + ")");
    }
    done += static_cast<size_t>(n);
  }
  if (::close(fd) != 0)
    throw Error(target_.string() + ": write failed (" + std::strerror(errno) + ")");
}

void AtomicFile::commit() {
  syncPath(temp_, false);
  if (::rename(temp_.c_str(), target_.c_str()) != 0)
    throw Error(target_.string() + ": cannot move into place (" + std::strerror(errno) + ")");
  committed_ = true;
  syncPath(target_.parent_path(), true);
}

void writeFileAtomically(const std::filesystem::path& target, std::span<const std::byte> bytes) {
  AtomicFile f(target);
  f.write(bytes);
  f.commit();
}

void writeFileAtomically(const std::filesystem::path& target, std::string_view text) {
  writeFileAtomically(target, std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace aof
