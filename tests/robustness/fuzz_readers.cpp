// libFuzzer target over the program's text readers (built and run by fuzz.sh): sweep files
// (plan_sweep), progress.csv (RunDir::read_only), token and transition CSV files, GPT-2 BPE vocab
// and merges. The first byte picks the reader. A synthrl error is a clean refusal; a crash, a
// sanitizer report or any other exception is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "sweep.hpp"
#include "synthrl/algo/dt/detail/token_file.hpp"
#include "synthrl/io/run_dir.hpp"
#include "synthrl/synthetic/csv_io.hpp"
#include "synthrl/text/bpe.hpp"

namespace {
namespace fs = std::filesystem;

const fs::path& work_dir() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("synthrl-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

fs::path put(const std::string& name, const std::string& body) {
  const fs::path p = work_dir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc) << body;
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 5) {
      case 0:
        (void)synthrl::app::plan_sweep(put("sweep.json", body));
        break;
      case 1:
        put("progress.csv", body);
        (void)synthrl::RunDir::read_only(work_dir());
        break;
      case 2:
        (void)synthrl::detail::load_tokens(put("tokens.csv", body).string(), data[0] & 8, 0);
        break;
      case 3:
        (void)synthrl::read_transition_csv(put("transitions.csv", body).string());
        break;
      default: {
        const std::size_t cut = body.find('\0');
        (void)synthrl::Gpt2Bpe::from_strings(body.substr(0, cut),
                                             cut == std::string::npos ? "" : body.substr(cut + 1));
      }
    }
  } catch (const synthrl::Error&) {
  }
  return 0;
}
