// Lists split at a separator, number lists of the command line, vectors as text.

#include "dsrl/core/text.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"

namespace dsrl {
namespace {

TEST(Split, KeepsEveryFieldAsItIs) {
  struct Case {
    std::string text;
    std::vector<std::string> fields;
  };
  const std::vector<Case> cases = {
      {"a,b,c", {"a", "b", "c"}}, {"a,,b", {"a", "", "b"}}, {"", {""}},
      {",", {"", ""}},            {" a , b", {" a ", " b"}}, {"x1", {"x1"}},
  };
  for (const Case& c : cases) {
    const std::vector<std::string_view> got = split(c.text);
    ASSERT_EQ(got.size(), c.fields.size()) << c.text;
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], c.fields[i]) << c.text;
  }
  EXPECT_EQ(split("1;2", ';').size(), 2u);
}

TEST(SplitNames, DropsEmptyFields) {
  EXPECT_EQ(split_names("ds,,stl,"), (std::vector<std::string>{"ds", "stl"}));
  EXPECT_TRUE(split_names("").empty());
}

TEST(ParseNumberList, ReadsNumbersAndNamesTheBadItem) {
  EXPECT_EQ(parse_number_list("1, 2.5 ,-3e2", "--x0"), (std::vector<double>{1.0, 2.5, -300.0}));
  for (const char* bad : {"", "1,,2", "1,x", "1 2"}) {
    try {
      parse_number_list(bad, "--x0");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("--x0: '"), std::string::npos) << e.what();
    }
  }
}

TEST(VectorText, SixDigitsOrTheGivenForm) {
  Vector x(3);
  x << 1.0, 0.123456789, -2e-7;
  EXPECT_EQ(vector_text(x), "[1, 0.123457, -2e-07]");
  EXPECT_EQ(vector_text(Vector()), "[]");
  EXPECT_EQ(vector_text(x, [](double) { return std::string("n"); }), "[n, n, n]");
}

}  // namespace
}  // namespace dsrl
