// `import synthrl`: the generators, datasets, environments and trainers of the headers from
// Python. Errors keep the library's messages: InvalidArgument and OutOfRange become ValueError,
// IoError OSError, every other synthrl error RuntimeError (core/error.hpp).
#include "common.hpp"
#include "synthrl/core/version.hpp"
#include "synthrl/env/registry.hpp"

namespace py = pybind11;

PYBIND11_MODULE(synthrl, m) {
  m.doc() =
      "synthrl: synthetic pre-training for offline RL (C++ headers, Python bindings).\n\n"
      "Token generators (MarkovChain, IidTokens, IdentityTask, MappingTask) and transition\n"
      "generators (SyntheticMdp, IidTransitions, IdentityTransitions, MappingTransitions)\n"
      "return numpy arrays that own their C++ buffer (no copy); next(out=array) fills an\n"
      "existing int32 array in place. Dataset arrays are read-only views of the C++ storage.\n"
      "D4RL/Minari files, normalised scores, environments (Env: reset/step, rollout), the CQL\n"
      "and DT trainers with their pre-training (CqlTrainer, CqlPretrainer, DtTrainer,\n"
      "GptPretrainer) and the loss floors. Errors keep the library's messages: ValueError\n"
      "(invalid argument, out of range), OSError (files), RuntimeError (everything else).";
  m.attr("__version__") = synthrl::kVersion;
  m.attr("have_hdf5") =
#ifdef SYNTHRL_HAVE_HDF5
      true;
#else
      false;
#endif
  m.attr("have_mujoco") = synthrl::kHaveMujoco;

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const synthrl::IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const synthrl::InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const synthrl::OutOfRange& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const synthrl::Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  synthrl::python::bind_random(m);
  synthrl::python::bind_synthetic(m);
  synthrl::python::bind_data(m);
  synthrl::python::bind_env(m);
  synthrl::python::bind_train(m);
}
