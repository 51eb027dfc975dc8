#include "cli/options.hpp"

#include "core/error.hpp"

namespace tx::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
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
