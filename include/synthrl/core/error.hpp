#pragma once
/// @file core/error.hpp
/// One exception hierarchy. Every synthrl exception derives from `synthrl::Error` *and* from
/// the matching standard exception, so callers can catch either:
///
///   InvalidArgument  : std::invalid_argument  bad config, shape or value
///   OutOfRange       : std::out_of_range      token / action / index ids
///   LogicError       : std::logic_error       wrong call order
///   DataError        : std::runtime_error     malformed data (missing key, NaN, bad layout)
///   IoError          : std::runtime_error     file system / HDF5 / CSV failures
///   NumericalError   : std::runtime_error     NaN/Inf produced during training
///
/// Messages read "<Class>::<method>: <what> (got <x>, expected <y>)".

#include <stdexcept>
#include <string>

namespace synthrl {

/// Marker base of every synthrl exception.
class Error {
 public:
  virtual ~Error() = default;
  [[nodiscard]] virtual const char* what() const noexcept = 0;
};

#define SYNTHRL_DEFINE_ERROR(Name, StdBase)                                              \
  class Name : public StdBase, public Error {                                            \
   public:                                                                               \
    explicit Name(const std::string& msg) : StdBase(msg) {}                              \
    [[nodiscard]] const char* what() const noexcept override { return StdBase::what(); } \
  };

SYNTHRL_DEFINE_ERROR(InvalidArgument, std::invalid_argument)
SYNTHRL_DEFINE_ERROR(OutOfRange, std::out_of_range)
SYNTHRL_DEFINE_ERROR(LogicError, std::logic_error)
SYNTHRL_DEFINE_ERROR(DataError, std::runtime_error)
SYNTHRL_DEFINE_ERROR(IoError, std::runtime_error)
SYNTHRL_DEFINE_ERROR(NumericalError, std::runtime_error)

#undef SYNTHRL_DEFINE_ERROR

}  // namespace synthrl
