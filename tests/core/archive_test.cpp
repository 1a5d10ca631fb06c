// Binary archives and archive files: round trips, and every malformed input rejected with a
// message that names the file and the field.

#include "dsrl/core/archive.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "support/scratch.h"

namespace dsrl {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Archive, RoundTripsValuesArraysStringsAndGenerators) {
  Rng rng(7);
  rng.normal();  // leaves a spare normal in the state
  ArchiveWriter out;
  out.put<std::int32_t>(-3);
  out.put(2.5);
  out.put_array(std::vector<float>{1, 2, 3});
  out.put_string("hello");
  out.put_rng(rng);
  ArchiveWriter inner;
  inner.put<std::uint8_t>(9);
  out.put_archive(inner);
  ArchiveReader in(out.bytes(), "mem");
  EXPECT_EQ(in.get<std::int32_t>("a"), -3);
  EXPECT_EQ(in.get<double>("b"), 2.5);
  std::vector<float> v(3);
  in.get_array(std::span<float>(v), "c");
  EXPECT_EQ(v, (std::vector<float>{1, 2, 3}));
  EXPECT_EQ(in.get_string("d"), "hello");
  Rng back;
  in.get_rng(back, "e");
  EXPECT_EQ(back.state(), rng.state());
  const std::string_view nested = in.get_archive("f");
  EXPECT_EQ(nested.size(), 1u);
  EXPECT_TRUE(in.done());
}

TEST(Archive, MalformedInputNamesTheField) {
  ArchiveWriter out;
  out.put_array(std::vector<double>{1, 2});
  ArchiveReader wrong_length(out.bytes(), "f.bin");
  std::vector<double> three(3);
  EXPECT_EQ(message_of([&] { wrong_length.get_array(std::span<double>(three), "weights"); }),
            "f.bin: field 'weights' has 2 values where 3 were expected");
  const std::string cut = out.bytes().substr(0, 12);
  ArchiveReader truncated(cut, "f.bin");
  EXPECT_NE(message_of([&] { truncated.get_vector<double>("weights", 10); }).find("'weights'"),
            std::string::npos);
  ArchiveReader huge(out.bytes(), "f.bin");
  EXPECT_THROW(huge.get_vector<double>("w", 1), ParseError);
  ArchiveReader short_read(out.bytes(), "f.bin");
  short_read.get<std::uint64_t>("n");
  EXPECT_THROW(short_read.expect_done(), ParseError);
}

TEST(ArchiveFile, FramesChecksAndRejects) {
  const std::string dir = testing::make_temp_dir();
  const std::string path = dir + "/x.dsrl";
  write_archive_file(path, "DSRLTEST", 3, "payload");
  EXPECT_EQ(read_archive_file(path, "DSRLTEST", 3), "payload");
  EXPECT_NE(message_of([&] { read_archive_file(path, "DSRLTEST", 4); }).find("version 3"),
            std::string::npos);
  EXPECT_NE(message_of([&] { read_archive_file(path, "DSRLOTHR", 3); }).find("not a dsrl"),
            std::string::npos);
  std::string bytes = read_text_file(path);
  bytes[22] ^= 1;  // a payload byte
  EXPECT_NE(message_of([&] { archive_payload(bytes, "DSRLTEST", 3, path); }).find("corrupt"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              archive_payload(std::string_view(bytes).substr(0, 30), "DSRLTEST", 3, path);
            }).find("truncated"),
            std::string::npos);
  EXPECT_THROW(read_archive_file(dir + "/missing", "DSRLTEST", 3), Error);
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// A path that cannot be opened for reading because of its permissions: a file with none (as a
// user other than root), or a write-only procfs file (also as root); "" if there is none here.
std::string unreadable_path(const std::string& dir) {
  if (::geteuid() != 0) {
    const std::string path = dir + "/secret";
    std::ofstream(path) << "x";
    std::filesystem::permissions(path, std::filesystem::perms::none);
    return path;
  }
  const std::string proc = "/proc/sys/vm/compact_memory";
  return ::access(proc.c_str(), F_OK) == 0 && ::access(proc.c_str(), R_OK) != 0 ? proc : "";
}

TEST(InputFile, SaysWhyItCannotBeRead) {
  const std::string dir = testing::make_temp_dir();
  std::ofstream(dir + "/here.toml") << "x";
  EXPECT_EQ(input_file_problem(dir + "/here.toml", "task file"), "");
  EXPECT_EQ(input_file_problem(dir + "/dubns.toml", "task file"),
            "task file '" + dir + "/dubns.toml' does not exist");
  EXPECT_EQ(input_file_problem(dir + "/here.toml/x", "task file"),
            "task file '" + dir + "/here.toml/x' does not exist");
  EXPECT_EQ(input_file_problem(dir, "trace file"), "trace file '" + dir + "' is a directory");
  EXPECT_EQ(message_of([&] { read_text_file(dir + "/none.csv", "trace file"); }),
            "trace file '" + dir + "/none.csv' does not exist");
  EXPECT_EQ(read_text_file(dir + "/here.toml"), "x");
  const std::string secret = unreadable_path(dir);
  if (secret.empty()) GTEST_SKIP() << "no file here that permissions keep from root";
  EXPECT_EQ(input_file_problem(secret, "task file"), "task file '" + secret + "': permission denied");
  EXPECT_EQ(message_of([&] { read_text_file(secret); }), "file '" + secret + "': permission denied");
}

TEST(InputDirectory, SaysWhyItCannotBeRead) {
  const std::string dir = testing::make_temp_dir();
  std::ofstream(dir + "/file") << "x";
  EXPECT_EQ(input_directory_problem(dir, "run directory"), "");
  EXPECT_EQ(input_directory_problem(dir + "/R", "run directory"),
            "run directory '" + dir + "/R' does not exist");
  EXPECT_EQ(input_directory_problem(dir + "/file", "run directory"),
            "run directory '" + dir + "/file' is not a directory");
}

}  // namespace
}  // namespace dsrl
