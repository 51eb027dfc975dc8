#pragma once
/// \file The subcommands of `triaxkit`. Each takes the arguments after its name and returns the
/// exit code; errors propagate as exceptions to main (InputError -> 2, anything else -> 1).
#include <string>
#include <vector>

namespace tx::cli {

using Args = std::vector<std::string>;

int cmd_simulate(const Args& args);
int cmd_analyze(const Args& args);
int cmd_fit(const Args& args);
int cmd_table(const Args& args);
int cmd_correct(const Args& args);
int cmd_compare(const Args& args);
int cmd_convert(const Args& args);
int cmd_inspect(const Args& args);
int cmd_plot(const Args& args);
int cmd_demo(const Args& args);
int cmd_study(const Args& args);
int cmd_calibrate(const Args& args);
int cmd_xdmf(const Args& args);
int cmd_export(const Args& args);

}  // namespace tx::cli
