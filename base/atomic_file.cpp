#include "base/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>
#include <string>

#include "base/error.h"

namespace aof {
namespace {

// Absolute first: weakly_canonical leaves "x" relative but makes "./x" absolute.  Symbolic
// links of existing paths resolve, so a link to a file is that file.
std::filesystem::path resolvedPath(const std::filesystem::path& p) {
  return std::filesystem::weakly_canonical(std::filesystem::absolute(p));
}

std::filesystem::path temporaryName(const std::filesystem::path& target) {
  std::random_device rd;
  const unsigned long tag =
      (static_cast<unsigned long>(rd()) << 16) ^ static_cast<unsigned long>(::getpid());
  // The target's name, cut to 100 bytes so that a long one (or a temporary file's, when a
  // writer writes to another's temporary path) still gives a name under NAME_MAX (255).
  std::string stem = target.filename().string();
  if (stem.size() > 100) stem.resize(100);
  // Appended piece by piece: GCC 12's -Wrestrict misfires on `"." + std::string&&`
  // (GCC bug 105329).
  std::string name = ".";
  name += stem;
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

const std::filesystem::path& OutputFiles::add(const std::filesystem::path& target,
                                              const std::string& flag) {
  const std::filesystem::path dir = target.parent_path();
  if (target.filename().empty())
    throw Error(flag + " '" + target.string() + "': names a directory, not a file");
  if (!dir.empty() && !std::filesystem::is_directory(dir))
    throw Error(flag + " '" + target.string() + "': directory '" + dir.string() +
                "' does not exist");
  if (std::filesystem::is_directory(target))
    throw Error(flag + " '" + target.string() + "': is a directory");
  const std::filesystem::path same = resolvedPath(target);
  for (size_t i = 0; i < files_.size(); ++i)
    if (resolvedPath(files_[i]->target()) == same)
      throw Error(flag + " '" + target.string() + "': names the same file as " + flags_[i]);
  for (const auto& [input, from] : inputs_)
    if (input == same)
      throw Error(flag + " '" + target.string() + "': names the same file as " + from +
                  ", which this command reads");
  flags_.push_back(flag);
  files_.push_back(std::make_unique<AtomicFile>(target));
  return files_.back()->temporaryPath();
}

void OutputFiles::addInput(const std::filesystem::path& source, const std::string& flag) {
  const std::filesystem::path same = resolvedPath(source);
  for (size_t i = 0; i < files_.size(); ++i)
    if (resolvedPath(files_[i]->target()) == same)
      throw Error(flags_[i] + " '" + files_[i]->target().string() + "': names the same file as " +
                  flag + ", which this command reads");
  inputs_.emplace_back(same, flag);
}

void OutputFiles::write(const std::filesystem::path& temporary,
                        const std::function<void(const std::filesystem::path&)>& fill) {
  for (size_t i = 0; i < files_.size(); ++i)
    if (files_[i]->temporaryPath() == temporary) {
      try {
        fill(temporary);
      } catch (const Error& e) {
        throw Error(flags_[i] + " '" + files_[i]->target().string() + "': " + e.what());
      }
      return;
    }
  throw Error(temporary.string() + ": not an output of this command");
}

void OutputFiles::commit() {
  for (const auto& f : files_)
    if (!std::filesystem::is_regular_file(f->temporaryPath()))
      throw Error(f->target().string() + ": was not written");
  for (const auto& f : files_) f->commit();
}

StagedDirectory::StagedDirectory(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  for (std::filesystem::path p = dir_; !p.empty() && !std::filesystem::exists(p, ec);
       p = p.parent_path()) {
    created_.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw Error(dir_.string() + ": cannot create output directory (" +
                (ec ? ec.message() : std::string("a file is in the way")) + ")");
  staging_ = temporaryName(dir_ / "staging");
  if (!std::filesystem::create_directory(staging_, ec) || ec)
    throw Error(dir_.string() + ": cannot write in the output directory (" +
                (ec ? ec.message() : std::string("the staging name is taken")) + ")");
}

StagedDirectory::~StagedDirectory() {
  std::error_code ec;
  if (!staging_.empty()) std::filesystem::remove_all(staging_, ec);
  if (committed_) return;
  for (const std::filesystem::path& p : created_)
    std::filesystem::remove(p, ec);  // only while empty, innermost first
}

void StagedDirectory::fill(const std::function<void()>& write) const {
  const auto renamed = [&](const char* what) {
    std::string message = what;
    const std::string from = staging_.string(), to = dir_.string();
    for (size_t at = message.find(from); at != std::string::npos;
         at = message.find(from, at + to.size()))
      message.replace(at, from.size(), to);
    return Error(message);
  };
  try {
    write();
  } catch (const Error& e) {
    throw renamed(e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    throw renamed(e.what());
  }
}

namespace {

// Whether every entry under `from` can move to its place under `to`: a directory onto nothing
// or onto a directory (merged into it), a file onto nothing, a file or a link.  Throws naming
// the first that cannot.
void checkMove(const std::filesystem::path& from, const std::filesystem::path& to) {
  for (const auto& e : std::filesystem::directory_iterator(from)) {
    const std::filesystem::path target = to / e.path().filename();
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(target, ec);
    if (e.is_directory()) {
      if (std::filesystem::is_directory(status))
        checkMove(e.path(), target);
      else if (std::filesystem::exists(status))
        throw Error(target.string() + ": is in the way of an output directory (not a directory)");
    } else if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status) &&
               !std::filesystem::is_symlink(status)) {
      throw Error(target.string() + ": is in the way of an output file (not a regular file)");
    }
  }
}

// Moves `from` to `to` (checked by checkMove): by rename, or, a directory onto one that exists,
// entry by entry into it, so that nothing of what is there is removed but what is replaced.
void moveInto(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  const bool directory = std::filesystem::is_directory(std::filesystem::symlink_status(from, ec));
  if (directory && std::filesystem::is_directory(std::filesystem::symlink_status(to, ec))) {
    for (const auto& e : std::filesystem::directory_iterator(from))
      moveInto(e.path(), to / e.path().filename());
    syncPath(to, true);
    return;
  }
  syncPath(from, directory);
  if (::rename(from.c_str(), to.c_str()) != 0)
    throw Error(to.string() + ": cannot move into place (" + std::strerror(errno) + ")");
}

}  // namespace

void StagedDirectory::commit(const std::string& last) {
  checkMove(staging_, dir_);
  std::vector<std::filesystem::path> names;
  bool hasLast = false;
  for (const auto& e : std::filesystem::directory_iterator(staging_)) {
    const std::filesystem::path name = e.path().filename();
    if (name == last)
      hasLast = true;
    else
      names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  if (hasLast) names.push_back(last);
  for (const auto& name : names) {
    moveInto(staging_ / name, dir_ / name);
    committed_ = true;  // something of the output is in place: the directory stays
  }
  committed_ = true;
  syncPath(dir_, true);
}

}  // namespace aof
