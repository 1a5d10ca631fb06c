#include "dsrl/nn/denormals.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

namespace dsrl::nn {

#if defined(__SSE__)
namespace {
constexpr unsigned int kFlushToZero = 0x8000;      // MXCSR bit 15
constexpr unsigned int kDenormalsAreZero = 0x0040;  // MXCSR bit 6
}  // namespace

ScopedFlushDenormals::ScopedFlushDenormals() : saved_(_mm_getcsr()) {
  _mm_setcsr(saved_ | kFlushToZero | kDenormalsAreZero);
}
ScopedFlushDenormals::~ScopedFlushDenormals() { _mm_setcsr(saved_); }
#else
ScopedFlushDenormals::ScopedFlushDenormals() = default;
ScopedFlushDenormals::~ScopedFlushDenormals() = default;
#endif

}  // namespace dsrl::nn
