// Output files that appear whole or not at all: bytes go to a temporary name in the same
// directory, are flushed to disk, and the file is renamed over the target on commit().  A
// writer destroyed without commit() (an error, an exception) removes its temporary file.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace aof {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // The temporary path, for libraries that write files by name (OpenEXR).
  const std::filesystem::path& temporaryPath() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void write(std::span<const std::byte> bytes);  // replaces the temporary file's content
  void commit();                                 // fsync + rename; throws aof::Error

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

void writeFileAtomically(const std::filesystem::path& target, std::span<const std::byte> bytes);
void writeFileAtomically(const std::filesystem::path& target, std::string_view text);

}  // namespace aof
