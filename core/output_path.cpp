#include "core/output_path.hpp"

#include <unistd.h>

#include "core/error.hpp"

namespace tx {
namespace fs = std::filesystem;

namespace {

std::string where(const fs::path& p, const std::string& option) {
  return option.empty() ? p.string() : option + " " + p.string();
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;  // false (not an error) when either does not exist
}

bool writable_dir(const fs::path& d) { return ::access(d.c_str(), W_OK | X_OK) == 0; }

fs::path folder_of(const fs::path& p) { return p.parent_path().empty() ? fs::path(".") : p.parent_path(); }

}  // namespace

void check_not_an_input(const fs::path& out, const std::vector<fs::path>& inputs, const std::string& option) {
  fs::path partial = out;
  partial += ".partial";
  auto check = [&](const fs::path& in) {
    for (const fs::path& o : {out, partial})
      if (same_file(o, in))
        throw InputError(where(out, option),
                         (o == out ? std::string("is the input ") : "its temporary " + o.string() + " is the input ") +
                             in.string() +
                             " (the same file): writing it would destroy the input; choose another output name");
  };
  for (const fs::path& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      for (const fs::directory_entry& e : fs::directory_iterator(in, ec))
        if (e.is_regular_file(ec)) check(e.path());
    } else {
      check(in);
    }
  }
}

void check_output_file(const fs::path& out, const std::string& option) {
  std::error_code ec;
  const fs::file_status st = fs::status(out, ec);
  if (fs::is_directory(st))
    throw InputError(where(out, option),
                     "is a directory; give a file name (inside it, e.g. " + (out / "out.csv").string() + ")");
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw InputError(where(out, option), "exists and is not a regular file");
  const fs::path dir = folder_of(out);
  if (!fs::is_directory(dir, ec))
    throw InputError(where(out, option),
                     "folder " + dir.string() + (fs::exists(dir, ec) ? " is not a folder" : " does not exist"));
  if (!writable_dir(dir))
    throw InputError(where(out, option), "folder " + dir.string() + " is not writable (permission denied)");
}

void check_output_dir(const fs::path& dir, const std::string& option) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(where(dir, option), "exists and is not a folder; give a folder name");
  fs::path d = dir;  // the folder, or its nearest existing parent (create_directories makes the rest)
  while (!fs::exists(d, ec)) {
    if (!d.has_parent_path() || d.parent_path() == d) {
      d = ".";
      break;
    }
    d = d.parent_path();
  }
  if (!fs::is_directory(d, ec)) throw InputError(where(dir, option), d.string() + " is not a folder");
  if (!writable_dir(d))
    throw InputError(where(dir, option), "folder " + d.string() + " is not writable (permission denied)");
}

}  // namespace tx
