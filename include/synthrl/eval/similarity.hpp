#pragma once
/// @file eval/similarity.hpp
/// The weight and feature analysis of the paper (arXiv:2310.17303, appendix "Analysis of how
/// Pre-training Effects DT Weights and Features"): how far fine-tuning moves a model's weights
/// and its features away from where they started (pre-trained, PT vs FT; or randomly
/// initialised, RI vs FT).
///
///   cosine:   cos(u, v) = <u, v> / sqrt(<u, u> <v, v>)        accumulated in double;
///             0 when u or v is the zero vector (PyTorch's eps convention in the limit);
///             clamped to [-1, 1]. For bit-identical u = v != 0 it is exactly 1
///             (sqrt(fl(x * x)) = x in IEEE arithmetic).
///   weights:  tensors of two parameter sets (nn/params.hpp) are matched by name; for a group
///             G of tensors (one tensor, one layer = the tensors sharing a name prefix before
///             the last '.', or all of them) the group's tensors are concatenated into one
///             flat vector u_G (before) and v_G (after):  cos_G = cos(u_G, v_G).
///   features: the hidden representations h_before(x_i), h_after(x_i) (N, D) of the same N
///             dataset rows:  mean_i cos(h_before(x_i), h_after(x_i)).
/// Tensors present on one side only are reported separately (a pre-training checkpoint shares
/// only part of the fine-tuned model); a name with two different shapes is an error.

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/nn/params.hpp"

namespace synthrl {

/// Running sums <u, v>, <u, u>, <v, v> of one cosine.
struct CosineAccumulator {
  double uv = 0.0, uu = 0.0, vv = 0.0;
  Index size = 0;  ///< scalars added

  /// Adds the pairs (u_k, v_k), k < n.
  template <class T>
  void add(const T* u, const T* v, Index n) {
    for (Index k = 0; k < n; ++k) {
      const double a = static_cast<double>(u[k]), b = static_cast<double>(v[k]);
      uv += a * b;
      uu += a * a;
      vv += b * b;
    }
    size += n;
  }
  /// cos(u, v) from the sums (see the file comment).
  [[nodiscard]] double cosine() const {
    if (uu == 0.0 || vv == 0.0) return 0.0;
    const double c = uv / std::sqrt(uu * vv);
    return std::clamp(c, -1.0, 1.0);
  }
};

/// cos(u, v) of two equally sized dense objects (any shape, compared element by element in
/// storage order). Throws InvalidArgument when the sizes differ.
template <class DU, class DV>
double cosine_similarity(const Eigen::DenseBase<DU>& u, const Eigen::DenseBase<DV>& v) {
  require(u.rows() == v.rows() && u.cols() == v.cols(), "cosine_similarity", "shapes",
          shape_str(u.rows(), u.cols()) + " vs " + shape_str(v.rows(), v.cols()), "equal");
  const auto ue = u.derived().eval();
  const auto ve = v.derived().eval();
  CosineAccumulator acc;
  acc.add(ue.data(), ve.data(), ue.size());
  return acc.cosine();
}

/// Mean over rows of the row-wise cosine: X, Y (N, D) -> (1/N) sum_i cos(X_i, Y_i).
/// Throws InvalidArgument on different shapes or N = 0.
template <std::floating_point T>
double mean_row_cosine(Eigen::Ref<const Mat<T>> X, Eigen::Ref<const Mat<T>> Y) {
  constexpr const char* kWhere = "mean_row_cosine";
  check_same_shape(kWhere, "Y", Y, X);
  require(X.rows() >= 1, kWhere, "rows", X.rows(), ">= 1");
  double total = 0.0;
  for (Index i = 0; i < X.rows(); ++i) {
    CosineAccumulator acc;
    acc.add(X.row(i).data(), Y.row(i).data(), X.cols());
    total += acc.cosine();
  }
  return total / static_cast<double>(X.rows());
}

/// Running mean of row cosines over several batches of one layer's features.
class FeatureSimilarity {
 public:
  /// Adds the rows of one batch; X, Y (N, D), D fixed across calls.
  template <std::floating_point T>
  void add(Eigen::Ref<const Mat<T>> X, Eigen::Ref<const Mat<T>> Y) {
    constexpr const char* kWhere = "FeatureSimilarity::add";
    check_same_shape(kWhere, "Y", Y, X);
    require(dim_ < 0 || X.cols() == dim_, kWhere, "feature dimension", X.cols(), dim_);
    dim_ = X.cols();
    for (Index i = 0; i < X.rows(); ++i) {
      CosineAccumulator acc;
      acc.add(X.row(i).data(), Y.row(i).data(), X.cols());
      sum_ += acc.cosine();
    }
    rows_ += X.rows();
  }
  [[nodiscard]] Index rows() const { return rows_; }
  [[nodiscard]] Index dim() const { return dim_ < 0 ? 0 : dim_; }
  /// Mean row cosine; LogicError before any row was added.
  [[nodiscard]] double mean() const {
    if (rows_ == 0) fail<LogicError>("FeatureSimilarity::mean", "no rows added");
    return sum_ / static_cast<double>(rows_);
  }

 private:
  double sum_ = 0.0;
  Index rows_ = 0;
  Index dim_ = -1;
};

/// How tensors are grouped into one cosine.
enum class SimilarityGroup {
  kTensor,  ///< one row per tensor ("qf1.fc0.weight")
  kLayer,   ///< tensors sharing the name before the last '.' ("qf1.fc0")
  kAll,     ///< every shared tensor in one vector ("all")
};

/// One row of a weight comparison.
struct WeightSimilarity {
  std::string name;     ///< tensor, layer or "all"
  double cosine = 0.0;  ///< cos(before, after) of the group
  Index size = 0;       ///< scalars in the group
  std::size_t tensors = 0;
};

/// Result of `weight_similarity`.
struct WeightComparison {
  std::vector<WeightSimilarity> rows;    ///< in the after-model's visiting order
  std::vector<std::string> only_before;  ///< tensors without a partner, by side
  std::vector<std::string> only_after;
};

/// The group name of a tensor name under `g`.
inline std::string similarity_group_name(std::string_view tensor, SimilarityGroup g) {
  if (g == SimilarityGroup::kAll) return "all";
  if (g == SimilarityGroup::kTensor) return std::string(tensor);
  const std::size_t dot = tensor.rfind('.');
  return std::string(dot == std::string_view::npos ? tensor : tensor.substr(0, dot));
}

/// Cosines of the tensors that `before` and `after` share by name (see the file comment), one
/// per group `group_of(tensor name)` (groups in order of first appearance in `after`).
/// Throws InvalidArgument when a shared name has two shapes or when nothing is shared.
template <class T, class GroupOf>
requires std::is_invocable_r_v<std::string, GroupOf&, std::string_view> WeightComparison
weight_similarity(const std::vector<ParamRef<T>>& before, const std::vector<ParamRef<T>>& after,
                  GroupOf&& group_of) {
  constexpr const char* kWhere = "weight_similarity";
  std::map<std::string, const ParamRef<T>*, std::less<>> by_name;
  for (const ParamRef<T>& p : before) {
    if (!by_name.emplace(p.name, &p).second)
      fail<InvalidArgument>(kWhere, "tensor name '" + p.name + "' appears twice in 'before'");
  }
  WeightComparison out;
  std::vector<std::string> order;
  std::map<std::string, CosineAccumulator> acc;
  std::map<std::string, std::size_t> count;
  std::map<std::string, bool, std::less<>> used;
  for (const ParamRef<T>& q : after) {
    auto it = by_name.find(q.name);
    if (it == by_name.end()) {
      out.only_after.push_back(q.name);
      continue;
    }
    const ParamRef<T>& p = *it->second;
    if (p.rows != q.rows || p.cols != q.cols)
      fail<InvalidArgument>(kWhere, "shape of '" + q.name + "'", shape_str(p.rows, p.cols),
                            shape_str(q.rows, q.cols));
    if (!used.emplace(q.name, true).second)
      fail<InvalidArgument>(kWhere, "tensor name '" + q.name + "' appears twice in 'after'");
    const std::string g = group_of(std::string_view(q.name));
    if (!acc.contains(g)) order.push_back(g);
    acc[g].add(p.value, q.value, q.size());
    ++count[g];
  }
  for (const ParamRef<T>& p : before)
    if (!used.contains(p.name)) out.only_before.push_back(p.name);
  if (order.empty())
    fail<InvalidArgument>(kWhere, "shared tensors", 0, ">= 1 (no tensor name is on both sides)");
  for (const std::string& g : order)
    out.rows.push_back({g, acc[g].cosine(), acc[g].size, count[g]});
  return out;
}

/// `weight_similarity` grouped by tensor, layer or all (`similarity_group_name`).
template <class T>
WeightComparison weight_similarity(const std::vector<ParamRef<T>>& before,
                                   const std::vector<ParamRef<T>>& after,
                                   SimilarityGroup group = SimilarityGroup::kLayer) {
  return weight_similarity(before, after,
                           [group](std::string_view n) { return similarity_group_name(n, group); });
}

/// `weight_similarity` of two modules' parameters (collected with `collect_params`).
template <class T, class ModuleA, class ModuleB>
WeightComparison module_similarity(ModuleA& before, ModuleB& after,
                                   SimilarityGroup group = SimilarityGroup::kLayer) {
  return weight_similarity<T>(collect_params<T>(before), collect_params<T>(after), group);
}

}  // namespace synthrl
