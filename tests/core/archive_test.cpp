// Binary archives and archive files: round trips, and every malformed input rejected with a
// message that names the file and the field.

#include "dsrl/core/archive.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace dsrl
