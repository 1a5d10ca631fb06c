#pragma once
// C += alpha * op(A) * op(B) on column-major matrices, through Eigen's blocked GEMM kernel with
// packing buffers owned by the caller. Eigen's own `noalias() = A * B` takes its packing buffers
// from the stack up to 128 KiB and from the heap above that; calling the kernel with a GemmScratch
// sized once keeps every update free of heap allocation whatever the layer sizes.

#include <Eigen/Core>
#include <cstddef>

namespace dsrl::nn {

enum class Op { none, transpose };

/// Packing buffers for gemm(), sized for the largest product they will serve. Not thread-safe:
/// one per thread.
template <class T>
class GemmScratch {
 public:
  GemmScratch() = default;
  /// Grows the buffers (never shrinks) so that products up to rows x cols x depth fit.
  void reserve(Eigen::Index rows, Eigen::Index cols, Eigen::Index depth);
  /// Blocking chosen for a product of this shape (kc, mc, nc as Eigen names them).
  static void blocking(Eigen::Index rows, Eigen::Index cols, Eigen::Index depth, Eigen::Index& kc,
                       Eigen::Index& mc, Eigen::Index& nc);
  T* block_a() { return a_.data(); }
  T* block_b() { return b_.data(); }
  Eigen::Index size_a() const { return a_.size(); }
  Eigen::Index size_b() const { return b_.size(); }

 private:
  Eigen::Matrix<T, Eigen::Dynamic, 1> a_, b_;
};

/// C(m x n) += alpha * op(A) * op(B), with op(A) m x k and op(B) k x n; lda, ldb, ldc are the
/// column strides of the stored (un-transposed) matrices. The scratch must have been reserved for
/// (m, n, k) or larger; it is checked (DSRL_ASSERT), never grown here.
template <class T>
void gemm(Op op_a, Op op_b, Eigen::Index m, Eigen::Index n, Eigen::Index k, T alpha, const T* a,
          Eigen::Index lda, const T* b, Eigen::Index ldb, T* c, Eigen::Index ldc,
          GemmScratch<T>& scratch);

}  // namespace dsrl::nn
