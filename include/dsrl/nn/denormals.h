#pragma once
// Subnormal floats are slow on x86: an operation that takes or makes one can cost about a hundred
// cycles. They appear on their own in training: a network input that is always zero (an unused
// slot of the R-MDP's reward history) gets zero gradients, and Adam's moments then decay by
// beta1/beta2 every step until they are subnormal (beta2 = 0.999 takes about 87k steps), after
// which every update that touches them runs several times slower. Flushing them to zero changes
// no result that matters (they are below 1.2e-38) and keeps runs reproducible.

namespace dsrl::nn {

/// While alive, the calling thread flushes subnormal results to zero and reads subnormal inputs
/// as zero (x86 MXCSR FTZ and DAZ, for float and double SIMD arithmetic). The previous mode is
/// restored on destruction. A no-op on processors without SSE.
class ScopedFlushDenormals {
 public:
  ScopedFlushDenormals();
  ~ScopedFlushDenormals();
  ScopedFlushDenormals(const ScopedFlushDenormals&) = delete;
  ScopedFlushDenormals& operator=(const ScopedFlushDenormals&) = delete;

 private:
  unsigned int saved_ = 0;
};

}  // namespace dsrl::nn
