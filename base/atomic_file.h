// Output files that appear whole or not at all: bytes go to a temporary name in the same
// directory, are flushed to disk, and the file is renamed over the target on commit().  A
// writer destroyed without commit() (an error, an exception) removes its temporary file.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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

// A command's output files, committed together: each is written under a temporary name beside
// its target, and commit() moves them all into place once every one is written, so that a
// failure on the way leaves every target as it was.  Each target is checked when it is added,
// before the work that fills it.
class OutputFiles {
 public:
  // Registers an output and returns the path to write it to.  Throws aof::Error, naming `flag`,
  // when the target's directory does not exist, the target is a directory or it is already an
  // output.
  const std::filesystem::path& add(const std::filesystem::path& target, const std::string& flag);
  // Registers a file the command reads (`flag` names where it comes from): an output that
  // names the same file, added before or after, is refused, since it would replace its input.
  void addInput(const std::filesystem::path& source, const std::string& flag);
  // Fills the output whose temporary path add() returned: `fill` writes that path; an
  // aof::Error from it is rethrown naming the flag and the target first.
  void write(const std::filesystem::path& temporary,
             const std::function<void(const std::filesystem::path&)>& fill);
  void commit();  // throws aof::Error

 private:
  std::vector<std::unique_ptr<AtomicFile>> files_;
  std::vector<std::string> flags_;
  std::vector<std::pair<std::filesystem::path, std::string>> inputs_;  // resolved path, flag
};

// An output directory whose new files appear together: they are written into staging() (a
// hidden directory inside it), and commit() checks that nothing is in their way, then renames
// each into the directory, the file named `last` (the manifest) after all the others.  A
// directory written into staging() is merged into one of that name: its files replace those of
// their names, and nothing else there is removed.
// Destroyed without commit(), it removes the staging directory and the directories it made:
// the file system is as it was.
class StagedDirectory {
 public:
  // Creates `dir` (and its parents) and the staging directory; throws aof::Error.
  explicit StagedDirectory(std::filesystem::path dir);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  const std::filesystem::path& staging() const { return staging_; }
  // Runs `write`, which fills staging(); an aof::Error from it is rethrown with the staging
  // directory's path in its message replaced by the output directory's, so that the message
  // names the file as the user will know it.
  void fill(const std::function<void()>& write) const;
  void commit(const std::string& last = "manifest.json");  // throws aof::Error

 private:
  std::filesystem::path dir_;
  std::filesystem::path staging_;
  std::vector<std::filesystem::path> created_;  // innermost first
  bool committed_ = false;
};

}  // namespace aof
