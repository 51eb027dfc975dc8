// libFuzzer harness: grains.csv and contacts.csv (separated by "\n====\n") through the generic
// CSV frame source.
#include <cstdint>

#include "core/error.hpp"
#include "fuzz_split.hpp"
#include "readers/generic_csv_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tx;
  using namespace tx::readers;
  std::vector<std::string_view> parts = tx::fuzz::split_parts(data, size, 2);
  try {
    GenericCsvSource src(
        std::make_unique<LineReader>(memory_bytes(parts[0]), "grains.csv"),
        parts.size() > 1 ? std::make_unique<LineReader>(memory_bytes(parts[1]), "contacts.csv") : nullptr, {});
    int n = 0;
    while (src.next() && ++n < 64) {}
  } catch (const tx::InputError&) {}
  return 0;
}
