#pragma once
// Output directories that one process writes at a time and that are replaced in one step.
//
// A FileLock is an exclusive flock on a lock file: the kernel releases it when the holder closes it
// or dies (SIGKILL included), so a crashed writer never leaves a stale lock. The holder writes its
// pid into the file, so that a process refused the lock can say who has it. After taking the lock
// the file is checked to still be the one at the path: a directory replaced meanwhile (below) has
// a new lock file, and the lock on the old one is dropped and taken again on the new.
//
// An OutputDirectory is a directory held for writing: its lock (PATH/dsrl.lock) taken, earlier
// output refused, kept, or replaced. Replacing builds the new content in a fresh sibling
// (PATH.dsrl-replace-PID, locked too) and commit() swaps the two directories in one step (Linux
// renameat2 with RENAME_EXCHANGE), then deletes the old content; a crash leaves the old directory
// or the new one at PATH, never a mix (and possibly the sibling, which may be deleted).

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace dsrl {

class FileLock {
 public:
  /// Takes the lock on `path` (creating the file, not its directory) if no one holds it, trying
  /// for up to `patience` (a probe by is_held() holds it for an instant).
  /// @returns nullopt if another process, or another FileLock of this one, holds it.
  /// @throws Error if the file cannot be created or opened.
  static std::optional<FileLock> try_acquire(const std::string& path,
                                             std::chrono::milliseconds patience = {});
  /// Waits until the lock is ours, polling; nullopt if `give_up` (may be empty) says so first.
  /// @throws Error as try_acquire.
  static std::optional<FileLock> acquire(const std::string& path,
                                         const std::function<bool()>& give_up);
  /// True if some process holds the lock at `path` (false if there is no such file).
  static bool is_held(const std::string& path);
  /// The pid the holder wrote into `path`, if the file holds one.
  static std::optional<long> holder(const std::string& path);

  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

  const std::string& path() const { return path_; }

 private:
  FileLock(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::string path_;
};

/// "process PID" (or "another process" when the lock file names none) for messages.
std::string lock_holder_text(const std::string& lock_path);

/// What opening an output directory does with earlier output in it.
enum class EarlierOutput {
  refuse,   ///< throw the caller's message
  keep,     ///< write into it (a resume)
  replace,  ///< build the new output beside it and swap it in (OutputDirectory::commit)
};

class OutputDirectory {
 public:
  /// The lock file every output directory holds while written.
  static constexpr const char* kLockName = "dsrl.lock";

  /// Opens `path` for writing by this process: creates it (and its parents) if missing and takes
  /// its lock. If `holds_output(path)` says it holds earlier output, `earlier` decides.
  /// @throws Error "`what`: PATH is in use by process PID ..." if another holds the lock;
  /// Error(`refusal`) if it holds earlier output and `earlier` is refuse; Error if the directory
  /// or its sibling cannot be created.
  static OutputDirectory open(const std::string& path, EarlierOutput earlier,
                              const std::function<bool(const std::string&)>& holds_output,
                              std::string_view what, const std::string& refusal);

  OutputDirectory(OutputDirectory&& other) noexcept;
  OutputDirectory& operator=(OutputDirectory&&) = delete;
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;
  /// Deletes a staging directory that was never committed; releases the locks.
  ~OutputDirectory();

  /// True if `dir` holds anything besides its lock file (false if it does not exist).
  static bool holds_files(const std::string& dir);

  const std::string& path() const { return path_; }
  /// True while new output is being built beside the old (until commit()).
  bool replacing() const { return !staging_.empty(); }
  /// Where to write now: the staging sibling while replacing(), else path().
  const std::string& target() const { return replacing() ? staging_ : path_; }
  /// Swaps the staging directory into place in one step and deletes the old content; nothing when
  /// not replacing(). Where the file system cannot exchange two directories, two renames (the old
  /// one aside, the new one in) are the fallback.
  /// @throws Error if the swap fails (the old directory is then untouched).
  void commit();

 private:
  OutputDirectory(std::string path, FileLock lock) : path_(std::move(path)), lock_(std::move(lock)) {}
  std::string path_;
  std::string staging_;
  FileLock lock_;
  std::optional<FileLock> staging_lock_;
};

}  // namespace dsrl
