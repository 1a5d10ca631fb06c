// The subnormal guard: inside it a product below FLT_MIN is zero and a subnormal input reads as
// zero; outside (before and after) IEEE gradual underflow is back.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dsrl/nn/denormals.h"

namespace dsrl::nn {
namespace {

// volatile keeps the compiler from folding the arithmetic at compile time.
float product(float a, float b) {
  volatile float x = a;
  volatile float y = b;
  return x * y;
}

TEST(ScopedFlushDenormals, FlushesInsideAndRestoresAfter) {
  const float subnormal = 1e-40f;
  ASSERT_EQ(std::fpclassify(product(1e-20f, 1e-20f)), FP_SUBNORMAL);
  {
    const ScopedFlushDenormals flush;
    EXPECT_EQ(product(1e-20f, 1e-20f), 0.0f);                 // result flushed (FTZ)
    EXPECT_EQ(product(subnormal, 1e30f), 0.0f);               // input read as zero (DAZ)
    EXPECT_FLOAT_EQ(product(1e-20f, 1e20f), 1.0f);            // normal numbers untouched
    {
      const ScopedFlushDenormals nested;
      EXPECT_EQ(product(1e-20f, 1e-20f), 0.0f);
    }
    EXPECT_EQ(product(1e-20f, 1e-20f), 0.0f);  // the inner guard restored the outer's mode
  }
  EXPECT_EQ(std::fpclassify(product(1e-20f, 1e-20f)), FP_SUBNORMAL);
  EXPECT_NEAR(product(subnormal, 1e30f), 1e-10f, 1e-15f);
}

}  // namespace
}  // namespace dsrl::nn
