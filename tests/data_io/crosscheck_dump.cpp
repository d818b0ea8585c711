// crosscheck_dump IN OUT.h5: loads a dataset (either layout) with synthrl and writes everything
// synthrl derives from it, for tools/h5py_crosscheck.py to compare against its numpy oracle.
#include <cstdio>
#include <exception>

#include "synthrl/data/format.hpp"

int main(int argc, char** argv) {
  using namespace synthrl;
  if (argc != 3) {
    std::fprintf(stderr, "usage: crosscheck_dump IN OUT.h5\n");
    return 2;
  }
  try {
    const Dataset d = load_dataset(argv[1]);
    auto f = h5::File::create(argv[2]);
    const auto& r = f.root();
    const auto n = static_cast<std::size_t>(d.size());
    r.write("observations", d.observations());
    r.write("actions", d.actions());
    r.write("rewards", d.rewards().data(), h5::Shape{n});
    r.write_bool("terminals", d.terminals());
    r.write_bool("timeouts", d.timeouts());
    if (d.has_next_observations()) r.write("next_observations", d.next_observations());
    const auto q = d.qlearning_transitions();
    std::vector<std::int64_t> rows(q.rows().begin(), q.rows().end());
    std::vector<std::uint8_t> done;
    for (Index k = 0; k < q.size(); ++k) done.push_back(q.done(k));
    r.write("q_rows", rows);
    r.write_bool("q_done", done);
    std::vector<std::int64_t> start, length;
    std::vector<double> ret;
    for (const auto& e : d.episodes()) {
      start.push_back(e.start);
      length.push_back(e.length);
      ret.push_back(e.ret);
    }
    r.write("ep_start", start);
    r.write("ep_length", length);
    r.write("ep_return", ret);
    const Vec<float> rtg = d.returns_to_go(), rtg99 = d.returns_to_go(0.99);
    r.write("rtg", rtg.data(), h5::Shape{n});
    r.write("rtg_099", rtg99.data(), h5::Shape{n});
    const auto s = d.obs_stats(), c = d.obs_stats(1e-6f, true);
    const auto dim = static_cast<std::size_t>(d.obs_dim());
    r.write("obs_mean", s.mean.data(), h5::Shape{dim});
    r.write("obs_std", s.std.data(), h5::Shape{dim});
    r.write("obs_mean_complete", c.mean.data(), h5::Shape{dim});
    r.write("obs_std_complete", c.std.data(), h5::Shape{dim});
    for (const auto& [key, arr] : d.extras()) r.write_array("extras/" + key, arr);
    r.write_attr("has_timeouts", static_cast<std::int64_t>(d.has_timeouts()));
    f.commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crosscheck_dump: %s\n", e.what());
    return 1;
  }
  return 0;
}
