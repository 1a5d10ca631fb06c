#pragma once
// A packing-free single-precision GEMM for the layer sizes of SAC (tens to a few hundred rows):
// C = [C +] A * op(B) [+ bias] followed by an element-wise epilogue, with A column-major. The
// column-major A is read in place (its column segments are contiguous) and B is broadcast one
// scalar at a time, so neither operand is packed; the epilogue (bias + ReLU in the forward pass,
// the ReLU/tanh derivative mask in the backward pass) is applied while the tile is in registers,
// saving the separate passes over C that Eigen's C += A * B would need.

#include <Eigen/Core>

namespace dsrl::nn::detail {

enum class Epilogue { none, relu, relu_grad, tanh_grad };

/// True when this build has the AVX-512 kernel; otherwise callers use Eigen.
bool have_fused_gemm();

/// C(m x n) = (accumulate ? C : 0) + A(m x k) * op(B) (+ bias(m) on every column), then:
/// relu: max(0, .); relu_grad: 0 where aux <= 0; tanh_grad: times (1 - aux^2); aux is m x n with
/// column stride ldc. op(B) is k x n; B is stored column-major with column stride ldb.
void fused_gemm(Eigen::Index m, Eigen::Index n, Eigen::Index k, const float* a, Eigen::Index lda,
                const float* b, bool transpose_b, Eigen::Index ldb, float* c, Eigen::Index ldc,
                bool accumulate, const float* bias, Epilogue epilogue, const float* aux);

}  // namespace dsrl::nn::detail
