#pragma once
/// @file env/mujoco/sim.hpp
/// RAII ownership of MuJoCo models and data, and loading a model from an MJCF string through
/// MuJoCo's virtual file system (no file is read or written).

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <string>

#include "synthrl/core/check.hpp"

namespace synthrl::mujoco {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles `xml` (an MJCF document) into a model. Throws DataError with MuJoCo's message.
inline ModelPtr load_model_from_string(const std::string& xml) {
  constexpr const char* kName = "synthrl_model.xml";
  auto vfs = std::make_unique<mjVFS>();  // large (filename table): keep it off the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) != 0)
    fail<IoError>("mujoco::load_model_from_string", "cannot create the in-memory model file");
  const int idx = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(kName, vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (m == nullptr)
    fail<DataError>("mujoco::load_model_from_string", std::string("MJCF rejected: ") + err);
  return ModelPtr(m);
}

/// A fresh `mjData` for `m`.
inline DataPtr make_data(const mjModel* m) {
  mjData* d = mj_makeData(m);
  if (d == nullptr) fail<IoError>("mujoco::make_data", "mj_makeData failed (out of memory?)");
  return DataPtr(d);
}

}  // namespace synthrl::mujoco
