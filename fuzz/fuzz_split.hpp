#pragma once
// Splits a fuzz input into parts at "\n====\n" (one part per input file of a reader).
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace tx::fuzz {
inline std::vector<std::string_view> split_parts(const std::uint8_t* data, std::size_t size, std::size_t max_parts) {
  std::string_view all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    std::size_t k = all.find("\n====\n");
    if (k == std::string_view::npos) break;
    parts.push_back(all.substr(0, k + 1));
    all.remove_prefix(k + 6);
  }
  parts.push_back(all);
  return parts;
}
}  // namespace tx::fuzz
