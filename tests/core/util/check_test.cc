#include "core/util/check.h"

#include <gtest/gtest.h>

namespace plantnerf {
namespace {

TEST(Check, PassingChecksDoNotThrow) {
  EXPECT_NO_THROW(THROW_CHECK(1 + 1 == 2));
  EXPECT_NO_THROW(THROW_CHECK_EQ(3, 3));
  EXPECT_NO_THROW(THROW_CHECK_LT(1.0, 2.0));
}

TEST(Check, FailureNamesFileLineAndExpression) {
  try {
    THROW_CHECK_MSG(2 < 1, "context {}", 42);
    FAIL() << "expected a throw";
  } catch (const InvariantError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("check_test.cc:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("2 < 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("context 42"), std::string::npos) << msg;
  }
}

TEST(Check, ComparisonPrintsBothOperands) {
  try {
    const int a = 3, b = 5;
    THROW_CHECK_EQ(a, b);
    FAIL();
  } catch (const InvariantError& e) {
    EXPECT_NE(std::string(e.what()).find("(3 vs 5)"), std::string::npos) << e.what();
  }
}

TEST(UserError, NamesWhereValueAndExpected) {
  const UserError e("plant/transforms.json:frames[2]", "transform_matrix is not rigid", "det 0.5",
                    "a rotation with det 1");
  EXPECT_EQ(std::string(e.what()),
            "plant/transforms.json:frames[2]: transform_matrix is not rigid (got det 0.5, "
            "expected a rotation with det 1)");
  EXPECT_EQ(e.where(), "plant/transforms.json:frames[2]");
  EXPECT_EQ(std::string(UserError("--alpha", "out of range", "1.5").what()),
            "--alpha: out of range (got 1.5)");
}

}  // namespace
}  // namespace plantnerf
