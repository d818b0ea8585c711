#pragma once
/// @file io/checkpoint.hpp
/// Training checkpoints in one HDF5 file (needs `synthrl::hdf5`): modules, optimiser states,
/// random-generator states, integer counters and string attributes (e.g. the JSON config).
///
///   CheckpointWriter w(path);             // writes <path>.tmp-XXXXXX beside path
///   w.add_module("actor", actor);         // /actor/<param name>      (rows, cols), float32|64
///   w.add_optimizer("actor_opt", opt);    // /actor_opt/<param name>/{exp_avg, exp_avg_sq, step}
///   w.add_rng("rng", rng);                // /rng                     uint64 (6)
///   w.set_counter("update", 1234);        // /counters/update         int64 scalar
///   w.set_attr("config", json_text);      // attribute "config" of /  (variable-length string)
///   w.commit();                           // rename onto path; without commit nothing appears
///
///   CheckpointReader r(path);
///   r.load_module("actor", actor); r.load_optimizer("actor_opt", opt); r.load_rng("rng", rng);
///   std::int64_t u = r.counter("update"); std::string cfg = r.attr("config");
///
/// Every value round-trips bit-exactly: tensors are stored in the module's own scalar type and
/// loading requires that type, the shape and the set of names to match (no silent conversion).
/// Each top-level object carries an attribute `kind` (module, optimizer, rng, tensor); the root
/// carries `synthrl_checkpoint` = format version. An optimiser group also stores `class`
/// ("Adam"/"AdamW"), `variant`, `steps` (step() calls), `lr`, `beta1`, `beta2`, `eps`,
/// `weight_decay`, and one subgroup per distinct tensor, named after its first occurrence, in
/// state order (attribute `index`).
///
/// Integrity: every dataset carries the int64 attribute `checksum` (ckpt_detail::checksum of its
/// values), checked when it is loaded, so a flipped byte in tensor data is a DataError naming
/// the tensor. Files of format version 1 (written before checksums) are loaded unverified.
///
/// Errors: a missing file, or one that is not HDF5, throws IoError; an HDF5 file that is not a
/// checkpoint, a missing or extra tensor, or a shape/dtype mismatch throws DataError naming the
/// tensor and both shapes; bad names throw InvalidArgument.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "synthrl/core/check.hpp"
#include "synthrl/core/error.hpp"
#include "synthrl/core/rng.hpp"
#include "synthrl/core/types.hpp"
#include "synthrl/io/detail/checkpoint_detail.hpp"
#include "synthrl/io/hdf5.hpp"
#include "synthrl/optim/param_module.hpp"

namespace synthrl {

/// Largest update counter (and milliseconds counter) a trainer accepts from a checkpoint: far
/// beyond any run, far below an overflow.
inline constexpr std::int64_t kMaxCheckpointUpdates = std::int64_t{1} << 50;

/// Writes a checkpoint; the file appears at `path` only on `commit()`.
class CheckpointWriter {
 public:
  /// Starts a checkpoint for `path` (its directory must exist). Throws IoError.
  explicit CheckpointWriter(const std::string& path) : file_(h5::File::create(path)) {
    file_.root().write_attr("synthrl_checkpoint", ckpt_detail::kFormatVersion);
    counters_.emplace(file_.root().create_group(ckpt_detail::kCounters));
  }

  /// Stores every parameter of `module` as /<name>/<param name>, shape (rows, cols).
  template <ParamModule Module>
  void add_module(const std::string& name, Module& module) {
    const h5::Group g = new_top("CheckpointWriter::add_module", name, "module");
    module.visit_params([&](std::string_view pname, auto& value, auto&) {
      ckpt_detail::check_name("CheckpointWriter::add_module", "parameter name", pname);
      write_tensor(g, std::string(pname), value.data(), value.rows(), value.cols());
    });
  }

  /// Stores an optimiser's state (Adam or AdamW): m, v and step per distinct tensor, plus its
  /// hyper-parameters and step() count.
  template <class Optimizer>
  void add_optimizer(const std::string& name, Optimizer& opt) {
    const h5::Group g = new_top("CheckpointWriter::add_optimizer", name, "optimizer");
    g.write_attr("class", std::string(opt.kind()), kFixed);
    g.write_attr("variant", ckpt_detail::variant_name(opt), kFixed);
    g.write_attr("steps", static_cast<std::int64_t>(opt.steps()));
    g.write_attr("lr", opt.lr());
    g.write_attr("beta1", opt.beta1());
    g.write_attr("beta2", opt.beta2());
    g.write_attr("eps", opt.eps());
    g.write_attr("weight_decay", opt.weight_decay());
    std::int64_t index = 0;
    opt.visit_state([&](std::string_view pname, auto& m, auto& v, std::int64_t& step) {
      ckpt_detail::check_name("CheckpointWriter::add_optimizer", "parameter name", pname);
      const h5::Group s = g.create_group(std::string(pname));
      s.write_attr("index", index++);
      write_tensor(s, "exp_avg", m.data(), m.rows(), m.cols());
      write_tensor(s, "exp_avg_sq", v.data(), v.rows(), v.cols());
      stamp(s.write_scalar("step", step), &step, sizeof step);
    });
  }

  /// Stores the full state of `rng` (6 uint64 words, see Rng::State).
  void add_rng(const std::string& name, const Rng& rng) {
    ckpt_detail::check_name("CheckpointWriter::add_rng", "name", name);
    ckpt_detail::check_free(file_.root(), "CheckpointWriter::add_rng", name);
    const Rng::State s = rng.save();
    const h5::Dataset d = file_.root().write(name, s.words, h5::Shape{6});
    d.write_attr("kind", std::string("rng"), kFixed);
    stamp(d, s.words, sizeof s.words);
  }

  /// Stores a free-standing matrix (normaliser statistics and the like) as /<name>.
  template <class T>
  void add_tensor(const std::string& name, const Mat<T>& m) {
    static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>);
    ckpt_detail::check_name("CheckpointWriter::add_tensor", "name", name);
    ckpt_detail::check_free(file_.root(), "CheckpointWriter::add_tensor", name);
    write_tensor(file_.root(), name, m.data(), m.rows(), m.cols())
        .write_attr("kind", std::string("tensor"), kFixed);
  }

  /// Sets integer counter `name` (replaces an earlier value).
  void set_counter(const std::string& name, std::int64_t value) {
    ckpt_detail::check_name("CheckpointWriter::set_counter", "name", name);
    if (counters_->exists(name))
      fail<InvalidArgument>("CheckpointWriter::set_counter", "counter '" + name + "' set twice");
    stamp(counters_->write_scalar(name, value), &value, sizeof value);
  }

  /// Sets string attribute `name` of the checkpoint (e.g. the JSON config).
  void set_attr(const std::string& name, const std::string& text) {
    ckpt_detail::check_name("CheckpointWriter::set_attr", "name", name);
    if (name == "synthrl_checkpoint")
      fail<InvalidArgument>("CheckpointWriter::set_attr", "attribute name", name,
                            "a name other than the reserved 'synthrl_checkpoint'");
    file_.root().write_attr(name, text, kFixed);
  }

  /// Closes the file and renames it onto the target path.
  void commit() {
    counters_.reset();
    file_.commit();
  }

 private:
  h5::Group new_top(const char* where, const std::string& name, const char* kind) {
    ckpt_detail::check_name(where, "name", name);
    ckpt_detail::check_free(file_.root(), where, name);
    h5::Group g = file_.root().create_group(name);
    g.write_attr("kind", std::string(kind), kFixed);
    return g;
  }
  template <class T>
  static h5::Dataset write_tensor(const h5::Group& g, const std::string& name, const T* data,
                                  Index rows, Index cols) {
    h5::Dataset d = g.write(
        name, data, h5::Shape{static_cast<std::size_t>(rows), static_cast<std::size_t>(cols)});
    stamp(d, data, static_cast<std::size_t>(rows * cols) * sizeof(T));
    return d;
  }
  static void stamp(const h5::Dataset& d, const void* data, std::size_t bytes) {
    d.write_attr(ckpt_detail::kChecksum, ckpt_detail::checksum(data, bytes));
  }

  // Strings are stored fixed-length, in the (checksummed) object headers: variable-length ones
  // live in HDF5's global heap, which has no checksum, and a damaged heap can crash a reader.
  static constexpr h5::StringKind kFixed = h5::StringKind::Fixed;

  h5::File file_;
  std::optional<h5::Group> counters_;
};

/// Reads a checkpoint written by `CheckpointWriter`.
class CheckpointReader {
 public:
  /// Opens `path`. IoError if missing or not HDF5; DataError if not a synthrl checkpoint.
  explicit CheckpointReader(const std::string& path)
      : file_(ckpt_detail::open(path)),
        version_(file_.root().read_attr<std::int64_t>("synthrl_checkpoint")) {}

  /// Format version of the file (1: written before checksums, read unverified).
  std::int64_t version() const { return version_; }

  /// Names of the stored top-level objects (modules, optimisers, rngs, tensors), in name order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (auto& n : file_.root().members())
      if (n != ckpt_detail::kCounters) out.push_back(n);
    return out;
  }
  bool has(const std::string& name) const {
    return name != ckpt_detail::kCounters && file_.root().exists(name);
  }

  /// Loads every parameter of `module` from /<name>. All tensors are checked (present, same
  /// dtype and shape, no extra ones in the file) before any is written.
  template <ParamModule Module>
  void load_module(const std::string& name, Module& module) const {
    const char* where = "CheckpointReader::load_module";
    const h5::Group g = top(where, name, "module");
    std::vector<std::string> seen;
    module.visit_params([&](std::string_view pname, auto& value, auto&) {
      seen.emplace_back(pname);
      check_tensor(where, g, name, seen.back(), value);
    });
    ckpt_detail::check_no_extra(where, g, name, seen);
    module.visit_params([&](std::string_view pname, auto& value, auto&) {
      read_tensor_into(g, name, std::string(pname), value);
    });
  }

  /// Restores an optimiser's m, v, per-tensor steps, step() count and learning rate. The
  /// optimiser must be of the stored class/variant over tensors of the same names and shapes.
  template <class Optimizer>
  void load_optimizer(const std::string& name, Optimizer& opt) const {
    const char* where = "CheckpointReader::load_optimizer";
    const h5::Group g = top(where, name, "optimizer");
    const std::string cls = g.read_attr<std::string>("class");
    const std::string variant = g.read_attr<std::string>("variant");
    if (cls != opt.kind() || variant != ckpt_detail::variant_name(opt))
      fail<DataError>(where, "optimiser '" + name + "' type", cls + "/" + variant,
                      opt.kind() + "/" + ckpt_detail::variant_name(opt));
    std::vector<std::string> seen;
    std::int64_t index = 0;
    opt.visit_state([&](std::string_view pname, auto& m, auto& v, std::int64_t&) {
      seen.emplace_back(pname);
      const std::string path = name + "/" + seen.back();
      if (!g.exists(seen.back()) || g.kind(seen.back()) != h5::Kind::Group)
        fail<DataError>(where, "missing optimiser state '" + path + "' in '" + file_.path() + "'");
      const h5::Group s = g.group(seen.back());
      const auto stored_index = s.read_attr<std::int64_t>("index");
      if (stored_index != index)
        fail<DataError>(where, "state order of '" + path + "'", stored_index, index);
      ++index;
      check_tensor(where, s, path, "exp_avg", m);
      check_tensor(where, s, path, "exp_avg_sq", v);
      ckpt_detail::check_scalar_int(where, s, path + "/step");
    });
    ckpt_detail::check_no_extra(where, g, name, seen);
    opt.visit_state([&](std::string_view pname, auto& m, auto& v, std::int64_t& step) {
      const h5::Group s = g.group(std::string(pname));
      const std::string path = name + "/" + std::string(pname);
      read_tensor_into(s, path, "exp_avg", m);
      read_tensor_into(s, path, "exp_avg_sq", v);
      const h5::Dataset d = s.dataset("step");
      const std::int64_t stored = d.read<std::int64_t>().at(0);
      ckpt_detail::verify_checksum("CheckpointReader::load_optimizer", d, version_, path + "/step",
                                   &stored, sizeof stored);
      if (stored < 0)
        fail<DataError>("CheckpointReader::load_optimizer", "'" + path + "/step'", stored, ">= 0");
      step = stored;
    });
    const auto steps = g.read_attr<std::int64_t>("steps");
    if (steps < 0)
      fail<DataError>("CheckpointReader::load_optimizer", "steps of '" + name + "'", steps, ">= 0");
    opt.set_steps(steps);
    opt.set_lr(g.read_attr<double>("lr"));
  }

  /// Restores `rng` to the stored state.
  void load_rng(const std::string& name, Rng& rng) const { rng.restore(rng_state(name)); }
  /// The stored generator state.
  Rng::State rng_state(const std::string& name) const {
    const char* where = "CheckpointReader::load_rng";
    const h5::Dataset d = top_dataset(where, name, "rng");
    if (d.shape() != h5::Shape{6} || d.dtype() != DType::UInt64)
      fail<DataError>(where, "rng '" + name + "' layout",
                      std::string(dtype_name(d.dtype())) + " " + ckpt_detail::shape_text(d.shape()),
                      "uint64 (6)");
    Rng::State s{};
    d.read_into(s.words, 6);
    ckpt_detail::verify_checksum(where, d, version_, name, s.words, sizeof s.words);
    return s;
  }

  /// A matrix stored with `add_tensor`, in its stored type T.
  template <class T>
  Mat<T> tensor(const std::string& name) const {
    const char* where = "CheckpointReader::tensor";
    const h5::Dataset d = top_dataset(where, name, "tensor");
    if (d.dtype() != dtype_of<T>() || d.rank() != 2)
      fail<DataError>(where, "tensor '" + name + "'",
                      std::string(dtype_name(d.dtype())) + " " + ckpt_detail::shape_text(d.shape()),
                      std::string(dtype_name(dtype_of<T>())) + " of rank 2");
    Mat<T> m = d.read_matrix<T>();
    ckpt_detail::verify_checksum(where, d, version_, name, m.data(),
                                 static_cast<std::size_t>(m.size()) * sizeof(T));
    return m;
  }

  /// Integer counter `name`; DataError if absent.
  std::int64_t counter(const std::string& name) const {
    const h5::Group c = file_.root().group(ckpt_detail::kCounters);
    if (!c.exists(name))
      fail<DataError>("CheckpointReader::counter",
                      "missing counter '" + name + "' in '" + file_.path() + "'");
    ckpt_detail::check_scalar_int("CheckpointReader::counter", c, name);
    const h5::Dataset d = c.dataset(name);
    const std::int64_t v = d.read<std::int64_t>().at(0);
    ckpt_detail::verify_checksum("CheckpointReader::counter", d, version_, "counters/" + name, &v,
                                 sizeof v);
    return v;
  }
  /// Counter `name`, which must lie in [lo, hi]: DataError otherwise (a damaged file).
  std::int64_t counter(const std::string& name, std::int64_t lo, std::int64_t hi) const {
    const std::int64_t v = counter(name);
    if (v < lo || v > hi)
      fail<DataError>("CheckpointReader::counter",
                      "counter '" + name + "' in '" + file_.path() + "'", v,
                      "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool has_counter(const std::string& name) const {
    return file_.root().group(ckpt_detail::kCounters).exists(name);
  }

  /// String attribute `name`; DataError if absent.
  std::string attr(const std::string& name) const {
    if (!file_.root().has_attr(name))
      fail<DataError>("CheckpointReader::attr",
                      "missing attribute '" + name + "' in '" + file_.path() + "'");
    return file_.root().read_attr<std::string>(name);
  }
  bool has_attr(const std::string& name) const { return file_.root().has_attr(name); }

  const std::string& path() const { return file_.path(); }

 private:
  h5::Group top(const char* where, const std::string& name, const char* kind) const {
    ckpt_detail::check_kind(where, file_, name, kind, h5::Kind::Group);
    return file_.root().group(name);
  }
  h5::Dataset top_dataset(const char* where, const std::string& name, const char* kind) const {
    ckpt_detail::check_kind(where, file_, name, kind, h5::Kind::Dataset);
    return file_.root().dataset(name);
  }
  // Dataset `rel` of `g` must exist with `dst`'s scalar type and shape.
  template <class M>
  void check_tensor(const char* where, const h5::Group& g, const std::string& owner,
                    const std::string& rel, const M& dst) const {
    using T = typename M::Scalar;
    const std::string full = owner + "/" + rel;
    if (!g.exists(rel) || g.kind(rel) != h5::Kind::Dataset)
      fail<DataError>(where, "missing tensor '" + full + "' in '" + file_.path() + "'");
    const h5::Dataset d = g.dataset(rel);
    const h5::Shape want{static_cast<std::size_t>(dst.rows()),
                         static_cast<std::size_t>(dst.cols())};
    if (d.shape() != want)
      fail<DataError>(where, "tensor '" + full + "' shape", ckpt_detail::shape_text(d.shape()),
                      ckpt_detail::shape_text(want));
    if (d.dtype() != dtype_of<T>())
      fail<DataError>(where, "tensor '" + full + "' dtype", dtype_name(d.dtype()),
                      dtype_name(dtype_of<T>()));
  }
  template <class M>
  void read_tensor_into(const h5::Group& g, const std::string& owner, const std::string& rel,
                        M& dst) const {
    const h5::Dataset d = g.dataset(rel);
    d.read_into(dst.data(), static_cast<std::size_t>(dst.size()));
    ckpt_detail::verify_checksum("CheckpointReader", d, version_, owner + "/" + rel, dst.data(),
                                 static_cast<std::size_t>(dst.size()) * sizeof(dst.data()[0]));
  }

  h5::File file_;
  std::int64_t version_ = 0;
};

}  // namespace synthrl
