// Subcommands whose libraries have not landed yet: they say so and fail cleanly.
#include "cli/commands.hpp"
#include "core/error.hpp"

namespace tx::cli {
namespace {
[[noreturn]] void pending(const char* name) {
  throw InternalError(std::string("'") + name + "' is not available in this build yet");
}
}  // namespace
int cmd_study(const Args&) { pending("study"); }
}  // namespace tx::cli
