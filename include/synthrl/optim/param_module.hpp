#pragma once
/// @file optim/param_module.hpp
/// `ParamModule`: the concept of a module in the sense of nn/params.hpp, used by the optimiser
/// and clipping overloads that take a module instead of a `std::vector<ParamRef<T>>`.

#include <string_view>

namespace synthrl {

namespace detail {
/// Stand-in visitor used only to detect a `visit_params` member.
struct ParamVisitorProbe {
  template <class A, class B>
  void operator()(std::string_view, A&, B&) const {}
};
}  // namespace detail

/// A type with `template <class F> void visit_params(F&& f)` (see nn/params.hpp).
template <class M>
concept ParamModule = requires(M& m, detail::ParamVisitorProbe f) {
  m.visit_params(f);
};

}  // namespace synthrl
