#include "dsrl/nn/gemm.h"

#include <algorithm>

#include "dsrl/core/error.h"

namespace dsrl::nn {

namespace {

// Eigen's level3_blocking with externally owned buffers (its members are protected by design, for
// exactly this kind of subclass).
template <class T>
class ExternalBlocking : public Eigen::internal::level3_blocking<T, T> {
 public:
  ExternalBlocking(Eigen::Index kc, Eigen::Index mc, Eigen::Index nc, T* a, T* b) {
    this->m_kc = kc;
    this->m_mc = mc;
    this->m_nc = nc;
    this->m_blockA = a;
    this->m_blockB = b;
  }
};

template <class T, int OrderA, int OrderB>
void run(Eigen::Index m, Eigen::Index n, Eigen::Index k, T alpha, const T* a, Eigen::Index lda,
         const T* b, Eigen::Index ldb, T* c, Eigen::Index ldc, GemmScratch<T>& scratch) {
  Eigen::Index kc = 0, mc = 0, nc = 0;
  GemmScratch<T>::blocking(m, n, k, kc, mc, nc);
  DSRL_ASSERT(kc * mc <= scratch.size_a() && kc * nc <= scratch.size_b());
  ExternalBlocking<T> blocking(kc, mc, nc, scratch.block_a(), scratch.block_b());
  Eigen::internal::general_matrix_matrix_product<Eigen::Index, T, OrderA, false, T, OrderB, false,
                                                 Eigen::ColMajor, 1>::run(m, n, k, a, lda, b, ldb,
                                                                          c, 1, ldc, alpha,
                                                                          blocking);
}

}  // namespace

template <class T>
void GemmScratch<T>::blocking(Eigen::Index rows, Eigen::Index cols, Eigen::Index depth,
                              Eigen::Index& kc, Eigen::Index& mc, Eigen::Index& nc) {
  kc = depth;
  mc = rows;
  nc = cols;
  Eigen::internal::computeProductBlockingSizes<T, T>(kc, mc, nc, Eigen::Index(1));
  kc = std::max<Eigen::Index>(kc, 1);
  mc = std::max<Eigen::Index>(mc, 1);
  nc = std::max<Eigen::Index>(nc, 1);
}

template <class T>
void GemmScratch<T>::reserve(Eigen::Index rows, Eigen::Index cols, Eigen::Index depth) {
  Eigen::Index kc = 0, mc = 0, nc = 0;
  blocking(rows, cols, depth, kc, mc, nc);
  // The packing routines round panels up to the register block; pad generously.
  const Eigen::Index need_a = kc * mc + 64, need_b = kc * nc + 64;
  if (a_.size() < need_a) a_.resize(need_a);
  if (b_.size() < need_b) b_.resize(need_b);
}

template <class T>
void gemm(Op op_a, Op op_b, Eigen::Index m, Eigen::Index n, Eigen::Index k, T alpha, const T* a,
          Eigen::Index lda, const T* b, Eigen::Index ldb, T* c, Eigen::Index ldc,
          GemmScratch<T>& scratch) {
  if (m == 0 || n == 0 || k == 0) return;
  if (m < 16) {
    // A few output rows (a critic's value, a policy head): one matrix-vector product per row beats
    // packing both operands for a blocked GEMM.
    using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
    using ConstMap = Eigen::Map<const Mat, 0, Eigen::OuterStride<>>;
    const ConstMap am(a, op_a == Op::none ? m : k, op_a == Op::none ? k : m,
                      Eigen::OuterStride<>(lda));
    const ConstMap bm(b, op_b == Op::none ? k : n, op_b == Op::none ? n : k,
                      Eigen::OuterStride<>(ldb));
    Eigen::Map<Mat, 0, Eigen::OuterStride<>> cm(c, m, n, Eigen::OuterStride<>(ldc));
    for (Eigen::Index i = 0; i < m; ++i) {
      if (op_a == Op::none && op_b == Op::none) {
        cm.row(i).noalias() += alpha * am.row(i) * bm;
      } else if (op_a == Op::none) {
        cm.row(i).noalias() += alpha * am.row(i) * bm.transpose();
      } else if (op_b == Op::none) {
        cm.row(i).noalias() += alpha * am.col(i).transpose() * bm;
      } else {
        cm.row(i).noalias() += alpha * am.col(i).transpose() * bm.transpose();
      }
    }
    return;
  }
  constexpr int C = Eigen::ColMajor, R = Eigen::RowMajor;
  if (op_a == Op::none && op_b == Op::none) {
    run<T, C, C>(m, n, k, alpha, a, lda, b, ldb, c, ldc, scratch);
  } else if (op_a == Op::none) {
    run<T, C, R>(m, n, k, alpha, a, lda, b, ldb, c, ldc, scratch);
  } else if (op_b == Op::none) {
    run<T, R, C>(m, n, k, alpha, a, lda, b, ldb, c, ldc, scratch);
  } else {
    run<T, R, R>(m, n, k, alpha, a, lda, b, ldb, c, ldc, scratch);
  }
}

template class GemmScratch<float>;
template class GemmScratch<double>;
template void gemm<float>(Op, Op, Eigen::Index, Eigen::Index, Eigen::Index, float, const float*,
                          Eigen::Index, const float*, Eigen::Index, float*, Eigen::Index,
                          GemmScratch<float>&);
template void gemm<double>(Op, Op, Eigen::Index, Eigen::Index, Eigen::Index, double, const double*,
                           Eigen::Index, const double*, Eigen::Index, double*, Eigen::Index,
                           GemmScratch<double>&);

}  // namespace dsrl::nn
