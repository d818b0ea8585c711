// TwoLane and LaneHelp: where tasks and offered pieces run, and errors.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "synthrl/core/detail/lane_help.hpp"

using namespace synthrl::detail;

TEST_CASE("LaneHelp: a lane done with its task runs the other's offered pieces", "[core][lanes]") {
  TwoLane lanes(2);
  LaneHelp help;
  const auto main_id = std::this_thread::get_id();
  int helped = 0, here = 0, offers = 0, mine_elsewhere = 0;
  // Lane 1 has nothing to do, so it serves; offers made before it starts serving run here.
  help.run(
      lanes,
      [&](LaneHelp::Side& side) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
        while (helped < 20 && std::chrono::steady_clock::now() < until) {
          std::thread::id mine{}, other{};
          side.split([&] { mine = std::this_thread::get_id(); },
                     [&] { other = std::this_thread::get_id(); });
          ++offers;
          if (mine != main_id) ++mine_elsewhere;
          if (other == main_id)
            ++here;
          else
            ++helped;
        }
      },
      [](LaneHelp::Side&) {});
  CHECK(helped == 20);
  CHECK(here + helped == offers);
  CHECK(mine_elsewhere == 0);  // the offering lane always runs its own piece

  // Both lanes busy with their own long tasks: whoever finishes first may help; every piece
  // runs exactly once.
  std::atomic<int> pieces{0};
  auto task = [&](LaneHelp::Side& side) {
    for (int k = 0; k < 200; ++k) side.split([&] { ++pieces; }, [&] { ++pieces; });
  };
  help.run(lanes, task, task);
  CHECK(pieces.load() == 800);
}

TEST_CASE("LaneHelp: one lane runs the other piece first, in place", "[core][lanes]") {
  TwoLane lanes(1);
  LaneHelp help;
  std::vector<int> order;
  help.run(
      lanes,
      [&](LaneHelp::Side& side) {
        side.split([&] { order.push_back(1); }, [&] { order.push_back(2); });
      },
      [&](LaneHelp::Side&) { order.push_back(3); });
  CHECK(order == std::vector<int>{2, 1, 3});
  LaneHelp::Side none;
  none.split([&] { order.push_back(4); }, [&] { order.push_back(5); });
  CHECK(order == std::vector<int>{2, 1, 3, 5, 4});
}

TEST_CASE("LaneHelp: errors in tasks and offered pieces reach the caller", "[core][lanes]") {
  TwoLane lanes(2);
  LaneHelp help;
  CHECK_THROWS_WITH(help.run(
                        lanes, [](LaneHelp::Side&) {},
                        [](LaneHelp::Side&) { throw std::runtime_error("lane 1 task"); }),
                    "lane 1 task");
  CHECK_THROWS_WITH(help.run(
                        lanes, [](LaneHelp::Side&) { throw std::runtime_error("lane 0 task"); },
                        [](LaneHelp::Side&) {}),
                    "lane 0 task");
  // A failing piece, wherever it ran (here or on the serving lane).
  for (int k = 0; k < 50; ++k) {
    CHECK_THROWS_WITH(help.run(
                          lanes,
                          [](LaneHelp::Side& side) {
                            side.split([] {}, [] { throw std::runtime_error("piece"); });
                          },
                          [](LaneHelp::Side&) {}),
                      "piece");
  }
  // Still usable afterwards.
  int sum = 0;
  help.run(
      lanes, [&](LaneHelp::Side& side) { side.split([&] { sum += 1; }, [&] { sum += 2; }); },
      [](LaneHelp::Side&) {});
  CHECK(sum == 3);
}
