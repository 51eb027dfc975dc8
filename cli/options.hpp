#pragma once
/// \file Boost.ProgramOptions glue shared by the subcommands: parsing with clear one-line
/// errors (exit 2), `--help` with a usage line and examples.
#include <boost/program_options.hpp>
#include <iostream>
#include <string>

#include "cli/commands.hpp"

namespace tx::cli {

namespace po = boost::program_options;

/// Parses `args` into `vm`. Returns false (after printing help) if --help was given.
/// Throws InputError for an unknown option, a missing value or a bad value.
bool parse_options(const std::string& command, const Args& args, po::options_description& opts,
                   const po::positional_options_description& positional, po::variables_map& vm,
                   const std::string& usage, const std::string& examples);

/// Writes the CLI error format: "triaxkit <cmd>: <message>" on one line.
std::string one_line(std::string s);

/// A memory size with its unit: "512MB", "2 GB", "1.5GiB", "800kB" (decimal and binary
/// prefixes); throws InputError naming `option` otherwise.
double parse_bytes(const std::string& text, const std::string& option);

/// The value of --threads: 1..1024, else InputError naming --threads.
int thread_count(int n);

}  // namespace tx::cli
