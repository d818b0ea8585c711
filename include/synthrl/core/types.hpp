#pragma once
/// @file core/types.hpp
/// Tensor types shared by the whole library. Activations are row-major `(rows, cols)`
/// matrices with one token or sample per row (the llm.c / NumPy layout).

#include <Eigen/Core>
#include <cstdint>

namespace synthrl {

using Index = Eigen::Index;

/// Row-major dynamic matrix, the activation and parameter type.
template <class T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
/// Row vector (biases, LayerNorm gains).
template <class T>
using RowVec = Eigen::Matrix<T, 1, Eigen::Dynamic, Eigen::RowMajor>;
/// Column vector (rewards, per-sample values).
template <class T>
using Vec = Eigen::Matrix<T, Eigen::Dynamic, 1>;

/// Views: pass `Ref<const Mat<T>>` into functions; maps wrap caller buffers without copying.
template <class T>
using MatRef = Eigen::Ref<Mat<T>>;
template <class T>
using ConstMatRef = Eigen::Ref<const Mat<T>>;
template <class T>
using MatMap = Eigen::Map<Mat<T>>;
template <class T>
using ConstMatMap = Eigen::Map<const Mat<T>>;

/// Integer token matrix `(B, L)`.
using TokenMat = Eigen::Matrix<std::int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace synthrl
