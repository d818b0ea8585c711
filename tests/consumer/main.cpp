// A tiny program that uses an installed synthrl through find_package(synthrl).
#include <synthrl/synthrl.hpp>

#include <iostream>

int main() {
  synthrl::Mat<float> m = synthrl::Mat<float>::Ones(2, 3);
  try {
    synthrl::check_cols("consumer", "m", m, 4);
  } catch (const synthrl::InvalidArgument& e) {
    std::cout << "synthrl " << synthrl::kVersion << ": " << e.what() << "\n";
    return m.sum() == 6.0f ? 0 : 1;
  }
  return 1;
}
