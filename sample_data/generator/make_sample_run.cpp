// Writes the bundled sample run: make_sample_run <out.h5>
#include <iostream>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "sample_data/generator/sample_run.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_sample_run <out.h5>\n";
    return 2;
  }
  try {
    const tx::sample::LatticeSpec spec;
    tx::RunWriter w(argv[1], tx::sample::lattice_meta(spec), {0, true});
    for (int k = 0; k < static_cast<int>(spec.deviator.size()); ++k) w.append(tx::sample::lattice_frame(spec, k));
    w.finish();
  } catch (const tx::InputError& e) {
    std::cerr << "make_sample_run: " << e.what() << "\n";
    return 2;
  }
  std::cout << argv[1] << "\n";
  return 0;
}
