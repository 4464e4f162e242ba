// onboard: the robot's mapping controller. Parses the command line, composes the chosen HAL
// backend with the core, runs the deterministic loop and writes the outputs.
#include <unistd.h>

#include <cstdio>

#include "firmware/cli/options.hpp"
#include "firmware/run/run.hpp"

int main(int argc, char** argv) {
  firmware::Options options;
  if (std::string err = firmware::parse_options(argc, argv, options); !err.empty()) {
    std::fprintf(stderr, "onboard: %s\n", err.c_str());
    return 2;
  }
  if (options.help) {
    std::fputs(firmware::help_text(), stdout);
    return 0;
  }
  std::FILE* progress = options.progress && isatty(fileno(stderr)) ? stderr : nullptr;
  firmware::RunOutcome outcome;
  switch (options.hal) {
    case firmware::HalKind::kReplay: outcome = firmware::run_replay(options, progress); break;
    case firmware::HalKind::kLinux: outcome = firmware::run_linux(options, progress); break;
    case firmware::HalKind::kSim: outcome = firmware::run_sim(options, progress); break;
  }
  if (outcome.exit_code != 0) {
    std::fprintf(stderr, "onboard: %s\n", outcome.error.c_str());
    return outcome.exit_code;
  }
  std::printf("onboard: wrote map.pgm, map.yaml, map.png, trajectory.txt, %ssummary.json to %s\n",
              options.hal == firmware::HalKind::kSim ? "truth.txt, " : "", options.out.c_str());
  return 0;
}
