#include "cli/options.hpp"

#include <cmath>
#include <utility>

#include "core/error.hpp"

namespace tx::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

double parse_bytes(const std::string& text, const std::string& option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  unit.erase(0, unit.find_first_not_of(' '));
  static const std::pair<const char*, double> kUnits[] = {
      {"B", 1},     {"kB", 1e3},    {"KB", 1e3},       {"MB", 1e6},          {"GB", 1e9},
      {"TB", 1e12}, {"KiB", 1024.}, {"MiB", 1048576.}, {"GiB", 1073741824.}, {"TiB", 1099511627776.}};
  if (used > 0 && std::isfinite(v) && v > 0)
    for (const auto& [name, factor] : kUnits)
      if (unit == name) return v * factor;
  throw InputError(option, "'" + text + "': expected a memory size with its unit, e.g. 4GB, 512MB or 2GiB");
}

int thread_count(int n) {
  if (n < 1 || n > 1024) throw InputError("--threads", std::to_string(n) + ": expected a thread count 1..1024");
  return n;
}

bool parse_options(const std::string& command, const Args& args, po::options_description& opts,
                   const po::positional_options_description& positional, po::variables_map& vm,
                   const std::string& usage, const std::string& examples) {
  opts.add_options()("help,h", "show this help");
  try {
    po::store(po::command_line_parser(args).options(opts).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::cout << "usage: triaxkit " << command << " " << usage << "\n\n" << opts << "\nexamples:\n" << examples;
      return false;
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw InputError("", "triaxkit " + command + ": " + one_line(e.what()) + " (see triaxkit " + command + " --help)");
  }
  return true;
}

}  // namespace tx::cli
