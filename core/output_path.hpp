#pragma once
/// \file Checks of an output path before anything is written, so that a bad `-o` is bad input
/// (exit 2, one line naming the option) and never destroys an input.
///
/// Sample use (a command reading `lab.csv` and writing `-o out.csv`):
/// ```
/// tx::check_output_file(out, "-o");
/// tx::check_not_an_input(out, {lab}, "-o");
/// ```
#include <filesystem>
#include <string>
#include <vector>

namespace tx {

/// Refuses (InputError) an output that resolves to one of `inputs`: the same file by path,
/// symbolic link or hard link (same device and inode), or whose temporary `<out>.partial`
/// does. A directory among `inputs` stands for the files directly in it.
void check_not_an_input(const std::filesystem::path& out, const std::vector<std::filesystem::path>& inputs,
                        const std::string& option);

/// An output file: not an existing directory, in an existing, writable folder.
void check_output_file(const std::filesystem::path& out, const std::string& option);

/// An output folder: not an existing file; the folder (or, if it does not exist yet, its
/// nearest existing parent) is a writable directory.
void check_output_dir(const std::filesystem::path& dir, const std::string& option);

}  // namespace tx
