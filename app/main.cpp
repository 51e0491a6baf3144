// hexsort command-line tool. Exit codes: 0 ok, 1 bad input, 2 usage, 3 internal failure.
#include <exception>
#include <vector>

#include "common.h"
#include "io.h"
#include "pipeline.h"

int main(int argc, char** argv) {
  using namespace hexsort::cli;
  hexsort::remove_temporaries_on_signals();  // Ctrl-C mid-write leaves no temporary file
  hexsort::tune_allocator();                 // freed blocks reused, not faulted in again
  CLI::App app{"hexsort: block-structured hex meshes and 2D abstractions of closed surfaces, by "
               "sorting a constrained Delaunay tetrahedralization.\nExit codes: 0 ok, 1 bad input, "
               "2 usage, 3 internal failure."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hexsort 0.1.0");
  // Each subcommand registers itself; the one that was parsed runs (others return -1).
  std::vector<Command> commands = {add_analyze_command(app), add_abstract_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (const Command& run : commands) {
      int code = run();
      if (code >= 0) return code;
    }
  } catch (const std::exception& e) {
    return fail(hexsort::Status::Internal(e.what()));
  }
  return 2;
}
