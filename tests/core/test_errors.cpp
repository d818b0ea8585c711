#include <catch2/catch.hpp>

#include "synthrl/synthrl.hpp"

using namespace synthrl;

TEST_CASE("Error: messages name the place, the value seen and the expectation", "[core]") {
  try {
    require(false, "Thing::method", "states", 0, "> 0");
    FAIL("no throw");
  } catch (const InvalidArgument& e) {
    CHECK(std::string(e.what()) == "Thing::method: states (got 0, expected > 0)");
  }
}

TEST_CASE("Error: every class is catchable as synthrl::Error and as its std base", "[core]") {
  CHECK_THROWS_AS(fail<InvalidArgument>("a", "b"), std::invalid_argument);
  CHECK_THROWS_AS(fail<OutOfRange>("a", "b"), std::out_of_range);
  CHECK_THROWS_AS(fail<LogicError>("a", "b"), std::logic_error);
  CHECK_THROWS_AS(fail<DataError>("a", "b"), std::runtime_error);
  CHECK_THROWS_AS(fail<IoError>("a", "b"), std::runtime_error);
  CHECK_THROWS_AS(fail<NumericalError>("a", "b"), std::runtime_error);
  try {
    fail<IoError>("File::open", "cannot open x.h5");
  } catch (const Error& e) {
    CHECK(std::string(e.what()) == "File::open: cannot open x.h5");
  }
}

TEST_CASE("check: shapes and finiteness", "[core]") {
  Mat<double> m = Mat<double>::Zero(2, 3);
  CHECK_NOTHROW(check_shape("f", "m", m, 2, 3));
  CHECK_THROWS_WITH(check_shape("f", "m", m, 3, 3), "f: m shape (got (2, 3), expected (3, 3))");
  CHECK_THROWS_AS(check_cols("f", "m", m, 4), InvalidArgument);
  m(1, 2) = std::nan("");
  CHECK_THROWS_AS(check_finite("f", "m", m), DataError);
  CHECK_THROWS_AS(check_positive("f", "temperature", 0.0), InvalidArgument);
  CHECK_THROWS_AS(check_positive("f", "temperature", std::nan("")), InvalidArgument);
  CHECK_NOTHROW(check_positive("f", "temperature", 0.5));
  Mat<float> empty;
  CHECK_THROWS_AS(require_forwarded("Linear::backward", empty), LogicError);
}
