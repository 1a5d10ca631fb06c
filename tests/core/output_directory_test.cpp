#include "dsrl/core/output_directory.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "support/scratch.h"

namespace dsrl {
namespace {

namespace fs = std::filesystem;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool holds_x(const std::string& dir) { return fs::exists(fs::path(dir) / "x"); }

TEST(FileLock, OneHolderAtATimeAndItsPid) {
  const std::string path = testing::make_temp_dir() + "/a.lock";
  EXPECT_FALSE(FileLock::is_held(path));
  {
    std::optional<FileLock> lock = FileLock::try_acquire(path);
    ASSERT_TRUE(lock.has_value());
    EXPECT_TRUE(FileLock::is_held(path));
    EXPECT_FALSE(FileLock::try_acquire(path).has_value());  // another description, same process
    EXPECT_EQ(FileLock::holder(path), static_cast<long>(::getpid()));
    EXPECT_EQ(lock_holder_text(path), "process " + std::to_string(::getpid()));
    FileLock moved = std::move(*lock);
    lock.reset();
    EXPECT_TRUE(FileLock::is_held(path));  // the moved-from object released nothing
  }
  EXPECT_FALSE(FileLock::is_held(path));
  EXPECT_TRUE(FileLock::try_acquire(path).has_value());
}

TEST(FileLock, TheKernelReleasesTheLockOfAKilledProcess) {
  const std::string path = testing::make_temp_dir() + "/a.lock";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::optional<FileLock> lock = FileLock::try_acquire(path);
    const char c = lock ? 'y' : 'n';
    [[maybe_unused]] const ssize_t n = ::write(ready[1], &c, 1);
    while (true) ::pause();
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, 'y');
  EXPECT_FALSE(FileLock::try_acquire(path).has_value());
  EXPECT_EQ(FileLock::holder(path), static_cast<long>(child));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(FileLock::try_acquire(path).has_value());
  ::close(ready[0]);
  ::close(ready[1]);
}

TEST(OutputDirectory, RefusesKeepsOrReplacesEarlierOutput) {
  const std::string dir = testing::make_temp_dir() + "/out";
  {
    OutputDirectory fresh = OutputDirectory::open(dir, EarlierOutput::refuse, holds_x, "test", "no");
    EXPECT_FALSE(fresh.replacing());
    EXPECT_EQ(fresh.target(), dir);
    write_file_atomically(dir + "/x", "old");
    // Held while the object lives: a second writer is refused with this process's pid.
    const std::string busy = message_of([&] {
      OutputDirectory::open(dir, EarlierOutput::keep, holds_x, "test", "no");
    });
    EXPECT_NE(busy.find("in use by process " + std::to_string(::getpid())), std::string::npos)
        << busy;
  }
  EXPECT_EQ(message_of([&] { OutputDirectory::open(dir, EarlierOutput::refuse, holds_x, "t", "held"); }),
            "held");
  { OutputDirectory kept = OutputDirectory::open(dir, EarlierOutput::keep, holds_x, "t", "no"); }
  EXPECT_EQ(read_text_file(dir + "/x"), "old");

  // Not committed: the old content stays and the sibling is gone.
  std::string staging;
  {
    OutputDirectory r = OutputDirectory::open(dir, EarlierOutput::replace, holds_x, "t", "no");
    ASSERT_TRUE(r.replacing());
    staging = r.target();
    EXPECT_NE(staging, dir);
    EXPECT_EQ(fs::path(staging).parent_path(), fs::path(dir).parent_path());
    write_file_atomically(staging + "/x", "half");
  }
  EXPECT_FALSE(fs::exists(staging));
  EXPECT_EQ(read_text_file(dir + "/x"), "old");

  {
    OutputDirectory r = OutputDirectory::open(dir, EarlierOutput::replace, holds_x, "t", "no");
    write_file_atomically(dir + "/stray", "of the old run");
    write_file_atomically(r.target() + "/x", "new");
    EXPECT_EQ(read_text_file(dir + "/x"), "old");
    r.commit();
    EXPECT_FALSE(r.replacing());
    EXPECT_EQ(read_text_file(dir + "/x"), "new");
    EXPECT_FALSE(fs::exists(dir + "/stray"));
    EXPECT_FALSE(fs::exists(staging));
    // The lock of the new directory is held.
    EXPECT_FALSE(FileLock::try_acquire(dir + "/" + OutputDirectory::kLockName).has_value());
  }
  EXPECT_TRUE(FileLock::try_acquire(dir + "/" + OutputDirectory::kLockName).has_value());
  EXPECT_EQ(std::distance(fs::directory_iterator(fs::path(dir).parent_path()),
                          fs::directory_iterator()),
            1);  // no sibling left
}

TEST(OutputDirectory, HoldsFilesIgnoresItsLock) {
  const std::string dir = testing::make_temp_dir();
  EXPECT_FALSE(OutputDirectory::holds_files(dir));
  EXPECT_FALSE(OutputDirectory::holds_files(dir + "/missing"));
  { OutputDirectory d = OutputDirectory::open(dir, EarlierOutput::refuse, OutputDirectory::holds_files, "t", "no"); }
  EXPECT_FALSE(OutputDirectory::holds_files(dir));
  write_file_atomically(dir + "/y", "");
  EXPECT_TRUE(OutputDirectory::holds_files(dir));
}

}  // namespace
}  // namespace dsrl
