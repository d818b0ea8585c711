#pragma once
// Shared helpers of the Python module: numpy arrays that own a C++ buffer or view one held by a
// Python object (no copy either way), int32 id inputs, and config classes built from keywords.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "synthrl/core/error.hpp"
#include "synthrl/core/types.hpp"

namespace synthrl::python {

namespace py = pybind11;

/// Element strides of a C-contiguous array of `shape`.
template <class T>
std::vector<py::ssize_t> c_strides(const std::vector<py::ssize_t>& shape) {
  std::vector<py::ssize_t> s(shape.size());
  py::ssize_t step = sizeof(T);
  for (std::size_t i = shape.size(); i-- > 0;) {
    s[i] = step;
    step *= shape[i];
  }
  return s;
}

/// A numpy array that owns `value` (moved to the heap and freed with the array): no copy.
/// `data` returns the first element of the moved value.
template <class Owned, class Data>
auto owning_array(Owned value, Data data, std::vector<py::ssize_t> shape) {
  auto* held = new Owned(std::move(value));
  py::capsule free_when_done(held, [](void* p) { delete static_cast<Owned*>(p); });
  auto* first = data(*held);
  using T = std::remove_cv_t<std::remove_pointer_t<decltype(first)>>;
  auto strides = c_strides<T>(shape);
  return py::array_t<T>(std::move(shape), std::move(strides), first, free_when_done);
}

/// A vector as a 1-D array that owns it.
template <class T>
py::array_t<T> own(std::vector<T> v) {
  const auto n = static_cast<py::ssize_t>(v.size());
  return owning_array(std::move(v), [](std::vector<T>& x) { return x.data(); }, {n});
}

/// A row-major Eigen matrix as a 2-D array that owns it.
template <class T>
py::array_t<T> own(Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m) {
  const std::vector<py::ssize_t> shape{m.rows(), m.cols()};
  return owning_array(
      std::move(m), [](auto& x) { return x.data(); }, shape);
}

/// An Eigen column or row vector as a 1-D array that owns it.
template <class T, int R, int C, int O>
requires(R == 1 || C == 1) py::array_t<T> own(Eigen::Matrix<T, R, C, O> v) {
  const std::vector<py::ssize_t> shape{v.size()};
  return owning_array(
      std::move(v), [](auto& x) { return x.data(); }, shape);
}

/// A read-only view of `data` whose lifetime is that of `owner` (numpy keeps `owner` as base).
template <class T>
py::array_t<T> view(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  auto strides = c_strides<T>(shape);
  py::array_t<T> a(std::move(shape), std::move(strides), data, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// A read-only bool view of 0/1 bytes (numpy's bool is one byte 0 or 1).
inline py::array bool_view(const std::uint8_t* data, py::ssize_t n, py::handle owner) {
  py::array a(py::dtype("bool"), {n}, {py::ssize_t{1}}, data, owner);
  a.attr("flags").attr("writeable") = false;
  return a;
}

/// int32 ids in; converted (one copy) only when the caller's array has another dtype or layout.
using Ids = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>;
inline std::span<const std::int32_t> span_of(const Ids& a) {
  return {a.data(), static_cast<std::size_t>(a.size())};
}
/// float32 (N, d) in, as an Eigen matrix (one copy).
using Floats = py::array_t<float, py::array::c_style | py::array::forcecast>;
inline Mat<float> matrix_of(const Floats& a, const char* where, const char* what) {
  if (a.ndim() != 2)
    throw InvalidArgument(std::string(where) + ": " + what + " rank (got " +
                          std::to_string(a.ndim()) + ", expected 2)");
  return ConstMatMap<float>(a.data(), a.shape(0), a.shape(1));
}

/// Adds keyword construction (`Config(states=10, length=64)`, unknown names are a TypeError), a
/// copy method and a repr listing every field to a bound config struct.
template <class C>
void add_config_methods(py::class_<C>& cls) {
  cls.def(py::init([](const py::kwargs& kw) {
            py::object o = py::cast(C{});
            for (const auto& [k, v] : kw) {
              const std::string name = py::str(k);
              if (name.empty() || name[0] == '_' || !py::hasattr(o, name.c_str()))
                throw py::type_error(std::string(py::str(py::type::of(o).attr("__name__"))) +
                                     "() got an unexpected keyword argument '" + name + "'");
              py::setattr(o, k, v);
            }
            return o.cast<C>();
          }),
          "Defaults of the C++ struct, overridden by keyword arguments (the field names).");
  cls.def(
      "copy", [](const C& c) { return C(c); }, "A copy of this configuration.");
  cls.def("__repr__", [](py::object self) {
    const py::object property = py::module_::import("builtins").attr("property");
    std::string out = std::string(py::str(py::type::of(self).attr("__name__"))) + "(";
    bool first = true;
    const py::object dir = py::module_::import("builtins").attr("dir");
    for (const auto& name : dir(py::type::of(self))) {
      const std::string n = py::str(name);
      if (n.empty() || n[0] == '_') continue;
      if (!py::isinstance(py::type::of(self).attr(name), property)) continue;
      out += (first ? "" : ", ") + n + "=" + std::string(py::repr(self.attr(name)));
      first = false;
    }
    return out + ")";
  });
}

/// Overrides fields of a copy of `base` from keyword arguments (as add_config_methods does).
template <class C>
C with_fields(const C& base, const py::kwargs& kw) {
  if (kw.empty()) return base;
  py::object o = py::cast(base);
  for (const auto& [k, v] : kw) {
    const std::string name = py::str(k);
    if (name.empty() || name[0] == '_' || !py::hasattr(o, name.c_str()))
      throw py::type_error("unexpected keyword argument '" + name + "'");
    py::setattr(o, k, v);
  }
  return o.cast<C>();
}

// Registration of each area (one translation unit each).
void bind_random(py::module_& m);
void bind_synthetic(py::module_& m);
void bind_data(py::module_& m);
void bind_env(py::module_& m);
void bind_train(py::module_& m);

}  // namespace synthrl::python
